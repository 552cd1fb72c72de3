# The two commands of the README, and a few for developers.
#   make run    build and start the controller on the simulated drive
#   make test   build and run every test: the dev build's suites, the concurrency tests
#               under TSan (test-tsan: loop, WebSocket server, command service), the unit and
#               integration suites under ASan+UBSan (test-asan), then each fuzz target for
#               30 s (FUZZ_SECONDS=3600 make test-fuzz for the long run).
CONFIG ?= config/paper_mecanum.json
JOBS ?= $(shell nproc)

.PHONY: deps run test test-dev test-tsan test-asan test-fuzz build release bench clean

deps:
	@scripts/install-deps.sh

build: deps
	cmake --preset dev >/dev/null
	cmake --build --preset dev -j $(JOBS)

release: deps
	cmake --preset release >/dev/null
	cmake --build --preset release -j $(JOBS)

run: build
	./build/dev/server/mecanumd --config $(CONFIG)

test: test-dev test-tsan test-asan test-fuzz

test-dev: build
	ctest --preset dev -j $(JOBS)

# The concurrency tests (ctest label "tsan") under ThreadSanitizer; builds only them.
test-tsan: deps
	cmake --preset tsan >/dev/null
	cmake --build --preset tsan -j $(JOBS) --target tsan_tests
	ctest --preset tsan

# The unit and integration suites (the real binary too) under ASan+UBSan; the
# asan preset leaves out the benchmarks and the browser, container and deploy suites.
test-asan: deps
	cmake --preset asan >/dev/null
	cmake --build --preset asan -j $(JOBS)
	ctest --preset asan -j $(JOBS)

# libFuzzer targets (tests/fuzz), FUZZ_SECONDS each (default 30); see docs/reliability.md.
test-fuzz: deps
	JOBS=$(JOBS) scripts/fuzz.sh

bench: release
	@echo "benchmarks built in build/release/bench; see bench/README.md"

clean:
	rm -rf build
