# The two entry points of the README. Both install what is missing first.
#   make demo   set up, build, run `compdisp demo -o out/demo`
#   make test   set up, build, run the whole test suite through CTest
# Other targets: build, test-portable (the non-AVX kernel forms), bench, sanitize
# (ASan+UBSan build and unit tests), fuzz (libFuzzer harnesses, FUZZ_SECONDS
# per harness, default 60; docs/hardening.md), clean.

BUILD     ?= build
JOBS      ?= $(shell nproc)
CMAKE_GEN := $(shell command -v ninja >/dev/null 2>&1 && echo "-G Ninja")

.PHONY: deps configure build demo test test-portable bench sanitize fuzz clean

deps:
	@scripts/install-deps

$(BUILD)/CMakeCache.txt:
	cmake -S . -B $(BUILD) $(CMAKE_GEN) -DCMAKE_BUILD_TYPE=Release

configure: deps $(BUILD)/CMakeCache.txt

build: configure
	cmake --build $(BUILD) -j $(JOBS)

# DEMO_FLAGS=--quick: the small built-in content (CI runs that).
demo: build
	$(BUILD)/apps/compdisp/compdisp demo --force -o out/demo $(DEMO_FLAGS)
	@echo "open out/demo/report.html"

test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

# The portable (non-AVX) forms of every vectorized kernel, so they cannot rot.
test-portable: build
	scripts/test-portable $(BUILD)

bench: build
	@scripts/install-deps --bench
	$(BUILD)/bench/bench_core
	$(BUILD)/bench/bench_bitdepth
	$(BUILD)/bench/bench_patterns
	$(BUILD)/bench/bench_hdr
	$(BUILD)/bench/bench_lightfield
	$(BUILD)/bench/bench_multiplanar --benchmark_filter="/(1|6|12|120|1024)/(10000|100000)/"
	$(BUILD)/bench/bench_curved
	bench/compare_imagemagick.sh $(BUILD)
	$(BUILD)/bench/bench_tonemap
	bench/compare_pfstmo.sh $(BUILD) lcd_office lcd lcd_bright crt

sanitize: deps
	cmake -S . -B $(BUILD)-asan $(CMAKE_GEN) -DCMAKE_BUILD_TYPE=Debug -DCOMPDISP_SANITIZE=ON -DCOMPDISP_BUILD_BENCH=OFF
	cmake --build $(BUILD)-asan -j $(JOBS)
	# LP_NUM_THREADS=0: llvmpipe rasterizes in the calling thread, so no GL
	# worker threads are alive when LeakSanitizer's exit-time tracer stops the
	# process (with them it sometimes crashed with signal 11 after a passing test).
	cd $(BUILD)-asan && LP_NUM_THREADS=0 ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 LSAN_OPTIONS=suppressions=$(CURDIR)/tests/lsan.supp:print_suppressions=0 \
	  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
	  ctest --output-on-failure -j $(JOBS)

# Every parser under libFuzzer (clang, ASan + UBSan) in $(BUILD)-fuzz; skips with a
# message where clang or libFuzzer is missing. The long run: make fuzz FUZZ_SECONDS=600
FUZZ_SECONDS ?= 60
fuzz:
	FUZZ_SECONDS=$(FUZZ_SECONDS) BUILD_FUZZ=$(BUILD)-fuzz JOBS=$(JOBS) scripts/fuzz

clean:
	rm -rf $(BUILD) $(BUILD)-asan $(BUILD)-fuzz out
