# rcac-train: the single-process trainer (acting, learning and evaluating in one loop; one run over MPI ranks).
add_executable(rcac-train train_main.cpp train_loop.cpp)
target_link_libraries(rcac-train PRIVATE rcac_actor rcac_learner rcac_mpi rcac_ipc CLI11::CLI11)
