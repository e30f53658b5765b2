# The `railsan` Python package (docs/python.md): the pybind11 module railsan._core over common/, and
# the package's pure-Python files beside it, in build/python/railsan/ so that
# `PYTHONPATH=build/python /usr/bin/python3 -c "import railsan"` works after deploy/build.sh.
# Debian's /usr/bin/python3 by default: the python3 first on PATH may be another one that cannot
# see Debian's numpy (-DPython_EXECUTABLE=... chooses another).
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "the Python the railsan module is built for")
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(Python 3 COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG)
if(NOT Python_FOUND OR NOT pybind11_FOUND)
  message(WARNING "railsan: no Python module (needs python3-dev and pybind11-dev: deploy/setup.sh installs them)")
  return()
endif()

set(RAILSAN_PYTHON_DIR ${CMAKE_BINARY_DIR}/python CACHE INTERNAL "where the railsan package is built")
pybind11_add_module(railsan_python MODULE bindings/module.cpp bindings/world.cpp bindings/team.cpp)
set_target_properties(railsan_python PROPERTIES OUTPUT_NAME _core LIBRARY_OUTPUT_DIRECTORY ${RAILSAN_PYTHON_DIR}/railsan)
target_compile_definitions(railsan_python PRIVATE RAILSAN_SOURCE_DATA_DIR="${RAILSAN_DATA_DIR}")
target_link_libraries(railsan_python PRIVATE railsan_env railsan_runner railsan_dqn railsan_checkpoint railsan_mapio
                      railsan_config railsan_render railsan_team_file fmt::fmt railsan_warnings)

# The package's Python files, copied whenever they change.
file(GLOB RAILSAN_PY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/railsan/*.py)
set(copied)
foreach(src ${RAILSAN_PY_SOURCES})
  get_filename_component(name ${src} NAME)
  add_custom_command(OUTPUT ${RAILSAN_PYTHON_DIR}/railsan/${name} COMMAND ${CMAKE_COMMAND} -E copy ${src} ${RAILSAN_PYTHON_DIR}/railsan/${name}
                     DEPENDS ${src} COMMENT "railsan package: ${name}")
  list(APPEND copied ${RAILSAN_PYTHON_DIR}/railsan/${name})
endforeach()
add_custom_target(railsan_python_files ALL DEPENDS ${copied})
add_dependencies(railsan_python railsan_python_files)

# Under the sanitizers (tests/sanitize.sh) the module links GCC's shared ASan and UBSan runtimes,
# not the static ones every executable gets (CMakeLists.txt): a runtime must live in the process's
# main program, and python3 is not built with one, so the suite preloads the shared runtimes into
# it (tests/python/run.sh).
if(RAILSAN_SANITIZE)
  get_target_property(module_link_options railsan_python LINK_OPTIONS)
  if(module_link_options)
    list(REMOVE_ITEM module_link_options -static-libasan -static-libubsan)
    set_target_properties(railsan_python PROPERTIES LINK_OPTIONS "${module_link_options}")
  endif()
endif()
