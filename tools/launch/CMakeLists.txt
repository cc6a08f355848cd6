# The launched system: rcac-launch (the supervisor of one run's processes and segments) and the two processes it
# starts, rcac-learner and rcac-actor. child_process.cpp is shared with rcac-bench system.
add_executable(rcac-learner learner_main.cpp resume_agreement.cpp)
target_link_libraries(rcac-learner PRIVATE rcac_actor rcac_learner rcac_mpi CLI11::CLI11)

add_executable(rcac-actor actor_main.cpp)
target_link_libraries(rcac-actor PRIVATE rcac_actor CLI11::CLI11)

add_executable(rcac-launch launch_main.cpp launcher.cpp launch_resume.cpp resume_agreement.cpp early_learner.cpp child_process.cpp segment_guard.cpp cpu_binding.cpp)
target_link_libraries(rcac-launch PRIVATE rcac_actor rcac_learner rcac_ipc CLI11::CLI11)
add_dependencies(rcac-launch rcac-learner rcac-actor rcac-inspect)
