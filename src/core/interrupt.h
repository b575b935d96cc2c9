// Interruption (Ctrl-C, `kill`, a closed terminal) without a half-written
// output. The compdisp program calls catch_interrupts() first thing in main:
// SIGINT, SIGTERM and SIGHUP are then blocked in every thread and received by
// one thread of their own (sigwait), which runs the registered cleanups in
// an ordinary thread context (so they may remove directories), prints one
// line and ends the process with 128 + the signal's number, as a shell does.
//
// A cleanup is registered for as long as an InterruptCleanup lives: OutputDir
// registers the removal of its staging folder (or, in place, of its
// unfinished temporaries). Writes in flight finish first: each file write and
// each sequence frame runs as an InterruptCleanup::Write, the cleanup waits
// until none is in flight, and a write that starts after the interruption
// waits for the end of the process (so nothing unfinished appears after the
// cleanup). Without catch_interrupts() (the test programs, a
// library user) nothing changes: the signals keep their default action.
#pragma once

#include <functional>

namespace compdisp {

// Idempotent; call before any thread is started (threads inherit the mask).
void catch_interrupts();

class InterruptCleanup {
public:
    explicit InterruptCleanup(std::function<void()> cleanup);
    ~InterruptCleanup();
    InterruptCleanup(const InterruptCleanup&) = delete;
    InterruptCleanup& operator=(const InterruptCleanup&) = delete;

    // A write that an interruption lets finish before it cleans up (nested
    // ones count once: a frame's files inside the frame).
    class Write {
    public:
        Write();
        ~Write();
        Write(const Write&) = delete;
        Write& operator=(const Write&) = delete;
    };

    // Runs `step` (e.g. moving the output into place) as a Write: an
    // interruption waits for it, then cleans up what is still registered.
    static void uninterrupted(const std::function<void()>& step);

private:
    const std::function<void()>* entry_ = nullptr;  // this registration in the list
};

}  // namespace compdisp
