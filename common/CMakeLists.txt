# One library per part. Dependencies flow one way:
#   runner -> recorder (render, runlog, config), policy registry (policy, dqn), protocol
#   dds (generated IDL types, participants, QoS) -> protocol -> sim -> base, OpenCV core/imgproc
#   dqn -> nn -> base (not sim)
#   mapgen (station generator) -> sim; mapio (ROS map files) -> sim
add_subdirectory(base)
add_subdirectory(sim)
add_subdirectory(mapio)
add_subdirectory(mapgen)
add_subdirectory(config)
add_subdirectory(grid)
add_subdirectory(policy)
add_subdirectory(render)
add_subdirectory(runlog)
add_subdirectory(protocol)
add_subdirectory(dds)
add_subdirectory(ros2)
add_subdirectory(runner)
add_subdirectory(app)
add_subdirectory(nn)
add_subdirectory(dqn)
add_subdirectory(checkpoint)
add_subdirectory(wifi)
add_subdirectory(env)
