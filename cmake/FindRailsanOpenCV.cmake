# Finds the three OpenCV modules railsan uses (core, imgproc, imgcodecs) without needing
# Debian's libopencv-dev meta package, which would pull in every module (and VTK, Qt, ...).
# Defines the imported targets OpenCV::core, OpenCV::imgproc, OpenCV::imgcodecs.
include(FindPackageHandleStandardArgs)

find_path(RailsanOpenCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4)
foreach(module core imgproc imgcodecs)
  find_library(RailsanOpenCV_${module}_LIBRARY NAMES opencv_${module})
endforeach()

find_package_handle_standard_args(RailsanOpenCV
  REQUIRED_VARS RailsanOpenCV_INCLUDE_DIR RailsanOpenCV_core_LIBRARY
                RailsanOpenCV_imgproc_LIBRARY RailsanOpenCV_imgcodecs_LIBRARY)

if(RailsanOpenCV_FOUND)
  foreach(module core imgproc imgcodecs)
    if(NOT TARGET OpenCV::${module})
      add_library(OpenCV::${module} UNKNOWN IMPORTED)
      set_target_properties(OpenCV::${module} PROPERTIES
        IMPORTED_LOCATION "${RailsanOpenCV_${module}_LIBRARY}"
        INTERFACE_INCLUDE_DIRECTORIES "${RailsanOpenCV_INCLUDE_DIR}")
    endif()
  endforeach()
  set_property(TARGET OpenCV::imgproc APPEND PROPERTY INTERFACE_LINK_LIBRARIES OpenCV::core)
  set_property(TARGET OpenCV::imgcodecs APPEND PROPERTY INTERFACE_LINK_LIBRARIES OpenCV::core)
endif()
