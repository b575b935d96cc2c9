#include "core/interrupt.h"

#include <pthread.h>
#include <signal.h>
#include <string.h>
#include <unistd.h>

#include <cstdio>
#include <list>
#include <mutex>
#include <thread>

namespace compdisp {

namespace {

// recursive: a cleanup may itself take the lock (OutputDir's checks), and
// uninterrupted() steps may construct or destroy registrations.
std::recursive_mutex& registry_mutex() {
    static std::recursive_mutex m;
    return m;
}
std::list<std::function<void()>>& registry() {
    static std::list<std::function<void()>> r;
    return r;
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
    bool cleaned = false;
    {
        // Held until the process ends: a commit in progress finishes first,
        // and nothing can commit or register after the cleanups ran.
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
    std::fprintf(stderr, "\ncompdisp: interrupted (%s)%s\n", strsignal(sig),
                 cleaned ? ": the unfinished output was removed, earlier output is untouched" : "");
    std::fflush(stderr);
    _exit(128 + sig);
}

}  // namespace

void catch_interrupts() {
    static std::once_flag once;
    std::call_once(once, [] {
        const sigset_t set = interrupt_signals();
        pthread_sigmask(SIG_BLOCK, &set, nullptr);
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

void InterruptCleanup::uninterrupted(const std::function<void()>& step) {
    std::lock_guard lock(registry_mutex());
    step();
}

}  // namespace compdisp
