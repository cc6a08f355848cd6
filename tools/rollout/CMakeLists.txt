# rcac-rollout: steps one task with random or fixed actions and writes its frames (no learning).
add_executable(rcac-rollout rollout_main.cpp)
target_link_libraries(rcac-rollout PRIVATE rcac_actor CLI11::CLI11)
