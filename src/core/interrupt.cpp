#include "core/interrupt.h"

#include <pthread.h>
#include <signal.h>
#include <string.h>
#include <unistd.h>

#include <condition_variable>
#include <cstdio>
#include <list>
#include <mutex>
#include <thread>

#include "core/console.h"

namespace compdisp {

namespace {

// recursive: a cleanup may itself construct or destroy registrations.
std::recursive_mutex& registry_mutex() {
    static std::recursive_mutex m;
    return m;
}
std::list<std::function<void()>>& registry() {
    static std::list<std::function<void()>> r;
    return r;
}

// Writes in flight, and whether the cleanup has begun (then no new one starts).
struct WriteGate {
    std::mutex m;
    std::condition_variable idle;
    int in_flight = 0;
    bool closed = false;
};
WriteGate& write_gate() {
    static WriteGate g;
    return g;
}
thread_local int write_depth = 0;  // this thread's nested Writes

// Waits until no write is in flight; from then on a new one never starts.
void close_write_gate() {
    WriteGate& g = write_gate();
    std::unique_lock lock(g.m);
    g.closed = true;
    g.idle.wait(lock, [&] { return g.in_flight == 0; });
}

sigset_t interrupt_signals() {
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGINT);
    sigaddset(&set, SIGTERM);
    sigaddset(&set, SIGHUP);
    return set;
}

void wait_for_interrupt() {
    const sigset_t set = interrupt_signals();
    int sig = 0;
    while (sigwait(&set, &sig) != 0) {
    }
    (void)console();  // made before any cleanup could run image code (it is, in main; this is cheap)
    close_write_gate();
    bool cleaned = false;
    {
        // Held until the process ends: nothing registers after the cleanups ran.
        registry_mutex().lock();
        cleaned = !registry().empty();
        for (auto it = registry().rbegin(); it != registry().rend(); ++it) {
            try {
                (*it)();
            } catch (...) {
                // best effort: the other cleanups still run
            }
        }
    }
    std::fprintf(console(), "\ncompdisp: interrupted (%s)%s\n", strsignal(sig),
                 cleaned ? ": the unfinished output was removed, earlier output is untouched" : "");
    _exit(128 + sig);
}

}  // namespace

void catch_interrupts() {
    static std::once_flag once;
    std::call_once(once, [] {
        const sigset_t set = interrupt_signals();
        pthread_sigmask(SIG_BLOCK, &set, nullptr);
        (void)console();  // fd 2 as the user gave it, before any read silences it
        std::thread(wait_for_interrupt).detach();
    });
}

InterruptCleanup::InterruptCleanup(std::function<void()> cleanup) {
    std::lock_guard lock(registry_mutex());
    registry().push_back(std::move(cleanup));
    // The entry is found again by address on destruction.
    entry_ = &registry().back();
}

InterruptCleanup::~InterruptCleanup() {
    std::lock_guard lock(registry_mutex());
    for (auto it = registry().begin(); it != registry().end(); ++it)
        if (&*it == entry_) {
            registry().erase(it);
            break;
        }
}

InterruptCleanup::Write::Write() {
    if (write_depth++ > 0) return;
    WriteGate& g = write_gate();
    std::unique_lock lock(g.m);
    // After an interruption's cleanup began: wait for the end of the process.
    g.idle.wait(lock, [&] { return !g.closed; });
    ++g.in_flight;
}

InterruptCleanup::Write::~Write() {
    if (--write_depth > 0) return;
    WriteGate& g = write_gate();
    std::lock_guard lock(g.m);
    if (--g.in_flight == 0) g.idle.notify_all();
}

void InterruptCleanup::uninterrupted(const std::function<void()>& step) {
    Write write;
    step();
}

}  // namespace compdisp
