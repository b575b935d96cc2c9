// The user's stderr, apart from file descriptor 2. Image reads silence fd 2
// for a moment (libpng prints its own copy of every error, image_io.cpp), and
// a line another thread writes then (an error, a warning, the interruption
// notice) would be lost. Everything meant for the user goes here instead.
#pragma once

#include <cstdio>

namespace compdisp {

// An unbuffered stream on a duplicate of fd 2, made on first use (the
// silencing makes sure it was made before fd 2 is redirected); stderr itself
// where a duplicate cannot be had.
std::FILE* console();

}  // namespace compdisp
