# Thin wrapper over CMake presets. `make demo` and `make test` install what
# is missing first (toolchains/install-deps.sh), so both work on a fresh
# Debian 12 machine.
PRESET ?= dev
JOBS ?= $(shell nproc)
DEMO_ARGS ?=

# The robot PC's aarch64 build, its tests under qemu-aarch64 and the
# native/cross comparison (docs/deployment.md); not part of `make test`.
CROSS_BUILD ?= build/cross-aarch64
NATIVE_BUILD ?= build/$(PRESET)
CROSS_TIMEOUT ?= 3600
# The device tests, whose millisecond windows (reorder, reopen) missed under
# qemu with two tests at once, run alone (RUN_SERIAL_EMULATED in
# tests/devices/CMakeLists.txt); the rest two at a time.
CROSS_TEST_JOBS ?= 2

.PHONY: deps build demo test asan test-asan fuzz format clean cross-deps cross-build cross-test cross-ci

deps:
	toolchains/install-deps.sh

build: deps
	cmake --preset $(PRESET)
	cmake --build --preset $(PRESET) -j $(JOBS)

demo: deps
	cmake --preset release
	cmake --build --preset release -j $(JOBS) --target tunnelslam
	./build/release/app/tunnelslam run --overwrite $(DEMO_ARGS)

test: build
	ctest --preset $(PRESET)

asan:
	$(MAKE) test PRESET=asan

# The fast module suites under AddressSanitizer + UBSan (the asan preset; CI
# runs it after `make test`): the readers, codecs, log, ROS 2 bags, graph and
# estimation, and the hostile inputs, not the survey-length suites
# (*_survey_tests, pipeline, app). ASAN_SUITES: tslam_<name>_tests to run.
ASAN_SUITES ?= hal log ros2 carmen registration graph estimation hostile
empty :=
space := $(empty) $(empty)
test-asan: deps
	cmake --preset asan
	cmake --build --preset asan -j $(JOBS) --target tunnelslam $(ASAN_SUITES:%=tslam_%_tests)
	ctest --preset asan -R '^tslam_($(subst $(space),|,$(strip $(ASAN_SUITES))))_tests: '

# Each libFuzzer target (tests/fuzz) for FUZZ_S seconds, clang with ASan +
# UBSan (the fuzz preset); fails on any finding. FUZZ_TARGETS: a subset
# (pcd ply ...). docs/benchmarks.md has execs/s per target.
FUZZ_S ?= 60
FUZZ_TARGETS ?=
fuzz:
	toolchains/install-deps.sh --fuzz
	cmake --preset fuzz
	cmake --build --preset fuzz -j $(JOBS) --target tslam_fuzzers
	tests/fuzz/run_fuzzers.sh build/fuzz $(FUZZ_S) $(FUZZ_TARGETS)

cross-deps:
	toolchains/install-deps.sh --cross aarch64

cross-build: cross-deps
	cmake --preset cross-aarch64 -B $(CROSS_BUILD)
	cmake --build $(CROSS_BUILD) -j $(JOBS)

# CROSS_TEST_EXCLUDE: a ctest -E regex of tests to leave out (none: the full set).
CROSS_TEST_EXCLUDE ?=
cross-test: cross-build
	cmake --preset $(PRESET) -B $(NATIVE_BUILD)
	cmake --build $(NATIVE_BUILD) -j $(JOBS) --target tunnelslam
	ctest --test-dir $(CROSS_BUILD) --output-on-failure -j $(CROSS_TEST_JOBS) --timeout $(CROSS_TIMEOUT) \
	  $(if $(CROSS_TEST_EXCLUDE),-E '$(CROSS_TEST_EXCLUDE)')
	toolchains/compare-native-cross.sh $(NATIVE_BUILD)/app/tunnelslam $(CROSS_BUILD)/app/tunnelslam

# What CI runs of the cross build (.ci/run, after `make test`): every suite
# but the app's and the bag and KITTI survey tests (their surveys are most of
# the ~17 min the full set takes under qemu), then the native/cross
# comparison, which runs a whole survey on aarch64.
cross-ci:
	$(MAKE) cross-test CROSS_TEST_EXCLUDE='^tslam_(app|devices_survey|ros2_survey|kitti_survey)_tests:'

format:
	git ls-files '*.cpp' '*.hpp' | xargs clang-format -i

clean:
	rm -rf build
