# rcac_ipc: shared-memory segments, replay lanes and sampler, weight board, control block, replay-ratio limiter.
# Depends on nothing of ours (only Boost.Interprocess and the C library).
add_library(rcac_ipc
  segment.cpp
  replay.cpp
  weight_board.cpp
  control.cpp
  limiter.cpp
  futex.cpp
  run_id.cpp
)
target_include_directories(rcac_ipc PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rcac_ipc PUBLIC Boost::headers Threads::Threads rt)
