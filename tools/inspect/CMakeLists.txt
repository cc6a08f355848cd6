# rcac-inspect: the read-only view of live runs' segments (status, JSON, frames as PNG).
add_executable(rcac-inspect inspect_main.cpp inspect_view.cpp inspect_frames.cpp)
target_link_libraries(rcac-inspect PRIVATE rcac_ipc rcac_common CLI11::CLI11 nlohmann_json::nlohmann_json)
