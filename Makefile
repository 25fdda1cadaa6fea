# Thin wrapper over CMake: all the logic lives in CMakeLists.txt.
BUILD ?= build
ASAN_BUILD ?= build-asan
JOBS ?= $(shell nproc)
CMAKE_FLAGS ?=

.PHONY: all deps configure test asan test-asan demo bench clean

all: deps configure
	cmake --build $(BUILD) -j $(JOBS)

deps:
	@tools/deps

configure:
	@test -f $(BUILD)/CMakeCache.txt || cmake -S . -B $(BUILD) $(CMAKE_FLAGS)

# Unit and integration tests of the normal build, then the sanitizer build's 'asan' label.
# Check's summary line of every runner is printed after CTest's own summary.
test: all asan
	@cd $(BUILD) && { ctest --output-on-failure -j $(JOBS) --timeout 900; rc=$$?; \
	  echo "== Check summaries ($(BUILD))"; grep -h '^[0-9]*%: Checks:' Testing/Temporary/LastTest.log; exit $$rc; }
	@cd $(ASAN_BUILD) && { ctest --output-on-failure -j $(JOBS) -L asan --timeout 900; rc=$$?; \
	  echo "== Check summaries ($(ASAN_BUILD), label asan)"; grep -h '^[0-9]*%: Checks:' Testing/Temporary/LastTest.log; exit $$rc; }

asan: deps
	@test -f $(ASAN_BUILD)/CMakeCache.txt || cmake -S . -B $(ASAN_BUILD) -DHANDEYE_ASAN=ON -DHANDEYE_JAVA=OFF -DCMAKE_BUILD_TYPE=Debug
	cmake --build $(ASAN_BUILD) -j $(JOBS)

test-asan: asan
	cd $(ASAN_BUILD) && ctest --output-on-failure -j $(JOBS) -L asan --timeout 900

demo: all
	tools/handeye demo

bench: all
	tools/handeye bench

clean:
	rm -rf $(BUILD) $(ASAN_BUILD)
