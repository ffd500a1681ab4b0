# The demo campaign: a small embedded case through every stage built so far.
# Run with `make demo` (which builds first). Every product is a file target, so an
# interrupted demo redoes only what is missing.
BIN ?= ../target/release
OUT ?= out/demo
RFGEN := $(BIN)/rfgen

FIELD_N ?= 64

.PHONY: all fields
all: fields
	@echo "demo: results in $(OUT)/"

fields: $(OUT)/random_a3.field $(OUT)/gradient_z.field

$(OUT)/random_a3.field:
	@mkdir -p $(OUT)
	$(RFGEN) random --dim 3 --n $(FIELD_N) --a 3 --seed 2019 -q -o $@ --vtk $(OUT)/random_a3.vti

$(OUT)/gradient_z.field:
	@mkdir -p $(OUT)
	$(RFGEN) gradient --dim 3 --n $(FIELD_N) --axis z --sign + -q -o $@ --vtk $(OUT)/gradient_z.vti
