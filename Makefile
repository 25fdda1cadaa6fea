# Thin wrapper over CMake: all the logic lives in CMakeLists.txt.
BUILD ?= build
ASAN_BUILD ?= build-asan
JOBS ?= $(shell nproc)
CMAKE_FLAGS ?=
MAKEFLAGS += --no-print-directory

.PHONY: all deps configure test asan test-asan demo bench clean

all: configure
	cmake --build $(BUILD) -j $(JOBS)

deps:
	@tools/deps

# Always (re)configure: cheap with a cache, and it picks up component folders (libvs/, test/x/)
# that appeared since the last configure (e.g. after a merge), which CMake alone would not see.
configure: deps
	@mkdir -p $(BUILD) && cmake -S . -B $(BUILD) $(CMAKE_FLAGS) > $(BUILD)/configure.log 2>&1 || { cat $(BUILD)/configure.log; exit 1; }

# Unit and integration tests of the normal build, then the sanitizer build's 'asan' label. Both
# always run; CTest's summary, then every Check runner's summary line (named), is printed for
# each; the target fails if either failed.
CHECK_SUMMARIES = awk '/^[0-9]+\/[0-9]+ Testing: /{t=$$3} /^[0-9]+%: Checks:/{print "  " t ": " $$0}' \
  Testing/Temporary/LastTest.log
test: all asan
	@rc=0; \
	echo "== ctest ($(BUILD))"; \
	( cd $(BUILD) && ctest --output-on-failure -j $(JOBS) --timeout 900 ) || rc=1; \
	echo "== Check summaries ($(BUILD))"; ( cd $(BUILD) && $(CHECK_SUMMARIES) ); \
	echo "== ctest ($(ASAN_BUILD), label asan)"; \
	( cd $(ASAN_BUILD) && ctest --output-on-failure -j $(JOBS) -L asan --timeout 900 ) || rc=1; \
	echo "== Check summaries ($(ASAN_BUILD), label asan)"; ( cd $(ASAN_BUILD) && $(CHECK_SUMMARIES) ); \
	if [ $$rc -ne 0 ]; then echo "== make test: FAILED"; else echo "== make test: all passed"; fi; \
	exit $$rc

asan: deps
	@mkdir -p $(ASAN_BUILD) && cmake -S . -B $(ASAN_BUILD) -DHANDEYE_ASAN=ON -DHANDEYE_JAVA=OFF -DCMAKE_BUILD_TYPE=Debug \
	  > $(ASAN_BUILD)/configure.log 2>&1 || { cat $(ASAN_BUILD)/configure.log; exit 1; }
	cmake --build $(ASAN_BUILD) -j $(JOBS)

test-asan: asan
	cd $(ASAN_BUILD) && ctest --output-on-failure -j $(JOBS) -L asan --timeout 900

demo: all
	tools/handeye demo --strict

bench: all
	tools/handeye bench

clean:
	rm -rf $(BUILD) $(ASAN_BUILD)
