// futex.h — Linux futex wait/wake on a 32-bit atomic in shared memory (process-shared: no FUTEX_PRIVATE_FLAG),
// so a waiting process wakes within microseconds of the other side's progress instead of polling.
#pragma once

#include <atomic>
#include <cstdint>

namespace rcac::ipc {

// Sleeps while *word == expected, at most timeout_us microseconds (spurious wake-ups are possible).
void futex_wait(std::atomic<uint32_t>* word, uint32_t expected, int64_t timeout_us);
// Wakes every waiter on word.
void futex_wake_all(std::atomic<uint32_t>* word);

}  // namespace rcac::ipc
