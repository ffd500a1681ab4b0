# The demo campaign: a small embedded case through every stage built so far.
# Run with `make demo` (which builds first). Every product is a file target, so an
# interrupted demo redoes only what is missing.
BIN ?= ../target/release
OUT ?= out/demo
RFGEN := $(BIN)/rfgen
MMED  := $(BIN)/mmed

FIELD_N ?= 64

.PHONY: all fields correlation
all: fields correlation
	@echo "demo: results in $(OUT)/"

fields: $(OUT)/random_a3.field $(OUT)/gradient_z.field
correlation: $(OUT)/mmed.json $(OUT)/mmed_sweep.csv

$(OUT)/random_a3.field:
	@mkdir -p $(OUT)
	$(RFGEN) random --dim 3 --n $(FIELD_N) --a 3 --seed 2019 -q -o $@ --vtk $(OUT)/random_a3.vti

$(OUT)/gradient_z.field:
	@mkdir -p $(OUT)
	$(RFGEN) gradient --dim 3 --n $(FIELD_N) --axis z --sign + -q -o $@ --vtk $(OUT)/gradient_z.vti

# Correlation length (MMED) of a 2D field, with the overlay of fitted circles and links.
$(OUT)/random2d_power_a3.field:
	@mkdir -p $(OUT)
	$(RFGEN) random --dim 2 --n 256 --a 3 --convention power --seed 2019 -q -o $@

$(OUT)/mmed.json: $(OUT)/random2d_power_a3.field
	$(MMED) measure $< --size 150 --overlay $(OUT)/mmed_overlay.png --circles $(OUT)/mmed_circles.csv -o $@ -q

# RAL against the spectral exponent a (the analogue of the seed's Table 1), with a chart.
$(OUT)/mmed_sweep.csv:
	@mkdir -p $(OUT)
	$(MMED) sweep --n 256 -R 4 --convention power --chart $(OUT)/mmed_sweep.png --chart $(OUT)/mmed_sweep.svg --csv $@ -q
