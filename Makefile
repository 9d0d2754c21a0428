# Thin wrapper over CMake presets. `make demo` and `make test` install what
# is missing first (toolchains/install-deps.sh), so both work on a fresh
# Debian 12 machine.
PRESET ?= dev
JOBS ?= $(shell nproc)
DEMO_ARGS ?=

.PHONY: deps build demo test asan format clean

deps:
	toolchains/install-deps.sh

build: deps
	cmake --preset $(PRESET)
	cmake --build --preset $(PRESET) -j $(JOBS)

demo: deps
	cmake --preset release
	cmake --build --preset release -j $(JOBS) --target tunnelslam
	./build/release/app/tunnelslam run $(DEMO_ARGS)

test: build
	ctest --preset $(PRESET)

asan:
	$(MAKE) test PRESET=asan

format:
	git ls-files '*.cpp' '*.hpp' | xargs clang-format -i

clean:
	rm -rf build
