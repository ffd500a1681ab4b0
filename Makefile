# ldpmkit: thin recipes, one line per stage. See README.md and docs/ARCHITECTURE.md.
CARGO ?= cargo
BIN   ?= $(CURDIR)/target/release
OUT   ?= out/demo

.PHONY: all build test lint fmt demo bench accuracy clean help

all: build

help:
	@echo "make build   release build of every tool (target/release/)"
	@echo "make test    the whole suite: cargo fmt --check, clippy -D warnings, all tests (release)"
	@echo "make demo    the pipeline on a small embedded case, results in $(OUT)/"
	@echo "make bench   benchmarks, peers included; figures go to docs/BENCHMARKS.md"
	@echo "make accuracy  speed-against-accuracy studies, reduced size (FULL=1: full size), in out/accuracy/"
	@echo "make fmt     format the code"
	@echo "make clean   remove target/ and out/"

build:
	$(CARGO) build --release --workspace --bins

lint:
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --release --workspace --all-targets -- -D warnings

test: lint
	$(CARGO) test --release --workspace

fmt:
	$(CARGO) fmt --all

demo: build
	$(MAKE) --no-print-directory -j 2 -f pipelines/demo.mk BIN=$(BIN) OUT=$(OUT)

bench: build
	bash bench/run.sh

# one case after another: the timings are the data
accuracy: build
	$(MAKE) --no-print-directory -j 1 -f pipelines/accuracy.mk BIN=$(BIN) OUT=out/accuracy FULL=$(or $(FULL),0)

clean:
	$(CARGO) clean
	rm -rf out
