// osmesa_context.h — the process's single OSMesa GL context, made current on a buffer at least as large as
// every renderer asked for. Internal to the renderer; must never be used from two threads at once.
#pragma once

namespace rcac {

// Makes the process-wide context current with a default framebuffer of at least width×height.
// Throws std::runtime_error with a readable message if OSMesa cannot create the context.
void osmesa_make_current(int width, int height);

}  // namespace rcac
