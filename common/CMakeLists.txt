# One library per part. Dependencies flow one way:
#   runlog, render, policy, config, mapio  ->  sim  ->  OpenCV core/imgproc
add_subdirectory(sim)
add_subdirectory(mapio)
add_subdirectory(config)
add_subdirectory(policy)
add_subdirectory(render)
add_subdirectory(runlog)
add_subdirectory(runner)
