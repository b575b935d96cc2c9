#include "core/console.h"

#include <fcntl.h>
#include <unistd.h>

namespace compdisp {

std::FILE* console() {
    static std::FILE* const stream = [] {
        std::fflush(stderr);
        const int fd = ::fcntl(2, F_DUPFD_CLOEXEC, 3);  // not inherited by a child the program starts
        if (fd < 0) return stderr;
        std::FILE* own = ::fdopen(fd, "w");
        if (!own) {
            ::close(fd);
            return stderr;
        }
        std::setvbuf(own, nullptr, _IONBF, 0);
        return own;
    }();
    return stream;
}

}  // namespace compdisp
