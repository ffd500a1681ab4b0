# The demo campaign: a small embedded case through every stage built so far.
# Run with `make demo` (which builds first). Every product is a file target, so an
# interrupted demo redoes only what is missing.
BIN ?= ../target/release
OUT ?= out/demo
RFGEN := $(BIN)/rfgen
MMED  := $(BIN)/mmed
PLACE := $(BIN)/place
TESS  := $(BIN)/tessellate
RUN   := $(BIN)/ldpm-run
NPZ   := $(BIN)/ldpm-npz
SPEC  := pipelines/configs/specimens/demo_cube50.toml
MAT   := pipelines/configs/materials/seed.toml
RUNCFG := pipelines/configs/runs/demo_cube_compression.toml
BEAMSPEC := pipelines/configs/specimens/demo_beam40x40x160.toml
BEAMCFG  := pipelines/configs/runs/demo_beam_bending.toml
BEAMZONES := pipelines/configs/specimens/demo_beam40x40x160_adaptive.toml

FIELD_N ?= 64
# the fields' .vti in mm of the 50 mm demo cube they govern (rfgen --domain), so that they
# overlay cube_pggf.vtp and the runs in ParaView
FIELD_DOMAIN := 50

# One line per stage: recipes are not echoed (`make demo V=1` echoes them), and the tools
# whose reports run to several lines write them to a `.log` beside their output.
ifneq ($(V),1)
.SILENT:
endif

.PHONY: all fields correlation placement tessellation runs adaptive interop
all: fields correlation placement tessellation runs adaptive interop campaign
	@echo "demo: results in $(OUT)/ (statistics and charts of the reduced campaign in $(OUT)/stats/)"

placement: $(OUT)/cube_irpp.particles $(OUT)/cube_pggf.particles
tessellation: $(OUT)/cube_irpp.tess $(OUT)/cube_pggf.tess $(OUT)/cube_irpp_ft.tess
runs: $(OUT)/run_cube_irpp/summary.json $(OUT)/run_beam_irpp/summary.json

fields: $(OUT)/random_a3.field $(OUT)/gradient_z.field
correlation: $(OUT)/mmed.json $(OUT)/mmed_surf.json $(OUT)/mmed_sweep.csv

$(OUT)/random_a3.field:
	@mkdir -p $(OUT)
	$(RFGEN) random --dim 3 --n $(FIELD_N) --a 3 --seed 2019 -q -o $@ --vtk $(OUT)/random_a3.vti --domain $(FIELD_DOMAIN)

$(OUT)/gradient_z.field:
	@mkdir -p $(OUT)
	$(RFGEN) gradient --dim 3 --n $(FIELD_N) --axis z --sign + -q -o $@ --vtk $(OUT)/gradient_z.vti --domain $(FIELD_DOMAIN)

# Correlation length (MMED) of a 2D field, with the overlay of fitted circles and links.
$(OUT)/random2d_power_a3.field:
	@mkdir -p $(OUT)
	$(RFGEN) random --dim 2 --n 256 --a 3 --convention power --seed 2019 -q -o $@

$(OUT)/mmed.json: $(OUT)/random2d_power_a3.field
	$(MMED) measure $< --size 150 --overlay $(OUT)/mmed_overlay.png --circles $(OUT)/mmed_circles.csv -o $@ -q > $@.log
	echo "mmed measure (components): $@"

# The same field with the seed's detector (SURF blobs on the filtered binary image).
$(OUT)/mmed_surf.json: $(OUT)/random2d_power_a3.field
	$(MMED) measure $< --detector surf --size 150 --overlay $(OUT)/mmed_surf_overlay.png --circles $(OUT)/mmed_surf_circles.csv -o $@ -q > $@.log
	echo "mmed measure (surf): $@"

# RAL against the spectral exponent a (the analogue of the seed's Table 1), with a chart.
$(OUT)/mmed_sweep.csv:
	@mkdir -p $(OUT)
	$(MMED) sweep --n 256 -R 4 --convention power --chart $(OUT)/mmed_sweep.png --chart $(OUT)/mmed_sweep.svg --csv $@ -q > $@.log
	echo "mmed sweep: $@"

# Meso-structures of the 50 mm demo cube: independent random placement and placement governed
# by the a = 3 random field (PGGF-R), with the sieve curve of the IRPP set.
$(OUT)/cube_irpp.particles: $(SPEC)
	@mkdir -p $(OUT)
	$(PLACE) -c $(SPEC) --scheme irpp --seed 1 -q -o $@ --vtk $(OUT)/cube_irpp.vtp --report $(OUT)/cube_irpp_place.json --sieve-plot $(OUT)/cube_irpp_sieve.png > $@.log
	echo "place (irpp): $@"

$(OUT)/cube_pggf.particles: $(SPEC) $(OUT)/random_a3.field
	$(PLACE) -c $(SPEC) --scheme pggf --field $(OUT)/random_a3.field --seed 1 -q -o $@ --vtk $(OUT)/cube_pggf.vtp --report $(OUT)/cube_pggf_place.json > $@.log
	echo "place (pggf): $@"

# LDPM tessellations (and one with a tensile-strength field on the facets).
$(OUT)/%.tess: $(OUT)/%.particles
	$(TESS) $< -o $@ --vtk $(OUT)/$*.vtu --report $(OUT)/$*_tess.json -q > $@.log
	echo "tessellate: $@"

$(OUT)/cube_irpp_ft.tess: $(OUT)/cube_irpp.particles $(OUT)/random_a3.field
	$(TESS) $< -o $@ --material-field $(OUT)/random_a3.field --property tensile_strength --mean 2.54 --cov 0.2 --transform lognormal -q > $@.log
	echo "tessellate (tensile-strength field): $@"

# The other tools' formats (docs/tessellate.md, docs/ARCHITECTURE.md "NumPy"): the IRPP cube as
# the LDPM preprocessor's files (Chrono::LDPM, jax-ldpm), read back on their own tets with the
# differences to their facets in cube_irpp_ldpm_pre.json, and as a NumPy archive.
interop: $(OUT)/cube_irpp_ldpm_pre.tess $(OUT)/cube_irpp.tess.npz

$(OUT)/ldpm_pre/LDPMgeo000-data-facets.dat: $(OUT)/cube_irpp.tess
	@mkdir -p $(OUT)/ldpm_pre
	$(TESS) export $< --ldpm-pre $(OUT)/ldpm_pre/LDPMgeo000 -q > /dev/null
	echo "tessellate export --ldpm-pre: $(OUT)/ldpm_pre/LDPMgeo000-*"

$(OUT)/cube_irpp_ldpm_pre.tess: $(OUT)/ldpm_pre/LDPMgeo000-data-facets.dat
	$(TESS) import --ldpm-pre $(OUT)/ldpm_pre -o $@ --report $(OUT)/cube_irpp_ldpm_pre.json -q > $@.log
	echo "tessellate import --ldpm-pre: $@"

$(OUT)/cube_irpp.tess.npz: $(OUT)/cube_irpp.tess
	$(NPZ) $< -o $@ > /dev/null
	echo "ldpm-npz: $@"

# Compression of the IRPP cube between frictional platens to past the peak (quick-look loading
# rate, docs/ldpm-run.md): curve.csv, summary.json, snapshots at the start, the peak and the end.
$(OUT)/run_cube_irpp/summary.json: $(OUT)/cube_irpp.tess $(MAT) $(RUNCFG)
	$(RUN) $< --material $(MAT) --config $(RUNCFG) -o $(OUT)/run_cube_irpp -q --tag geometry=cube --tag scheme=irpp --tag realization=0

# Three-point bending of the 40 × 40 × 160 mm beam on rollers as a lab runs it: curve.png
# charts the load against the load-point displacement, the net mid-span deflection and the
# CMOD; prepeak_dissipation.png shows where the energy went before the peak.
$(OUT)/beam_irpp.particles: $(BEAMSPEC)
	@mkdir -p $(OUT)
	$(PLACE) -c $(BEAMSPEC) --scheme irpp --seed 1 -q -o $@ > $@.log
	echo "place (beam, irpp): $@"

$(OUT)/run_beam_irpp/summary.json: $(OUT)/beam_irpp.tess $(MAT) $(BEAMCFG)
	$(RUN) $< --material $(MAT) --config $(BEAMCFG) -o $(OUT)/run_beam_irpp -q --tag geometry=beam --tag scheme=irpp --tag realization=0

# Model no more than the scene needs (docs/ldpm-run.md "Zoned tessellations", "Pilot"): the
# demo beam with d0 = 4 mm only through the depth within 30 mm of mid-span and over the
# supports, 8 mm elsewhere, its coarse region elastic (facets, wall time and the three measures
# against run_beam_irpp in its summary.json); and the pilot: an elastic pass of the beam at
# d0 = 8 everywhere to the fine beam's peak, whose proposal is pilot_beam/zones.toml. The
# yoke's support points sit in the coarse region (surface nodes 8 mm apart): a 12 mm radius.
adaptive: $(OUT)/run_beam_adaptive/summary.json $(OUT)/pilot_beam/pilot.json

$(OUT)/beam_adaptive.particles: $(BEAMSPEC) $(BEAMZONES)
	@mkdir -p $(OUT)
	$(PLACE) -c $(BEAMSPEC) -c $(BEAMZONES) --scheme irpp --seed 1 -q -o $@ --report $(OUT)/beam_adaptive_place.json > $@.log
	echo "place (beam, zoned): $@"

$(OUT)/run_beam_adaptive/summary.json: $(OUT)/beam_adaptive.tess $(MAT) $(BEAMCFG)
	$(RUN) $< --material $(MAT) --config $(BEAMCFG) -o $(OUT)/run_beam_adaptive -q --set gauge.0.radius=12 --tag geometry=beam --tag scheme=irpp --tag model=adaptive --tag realization=0

$(OUT)/beam_coarse.particles: $(BEAMSPEC)
	@mkdir -p $(OUT)
	$(PLACE) -c $(BEAMSPEC) --d0 8 --scheme irpp --seed 1 -q -o $@ > $@.log
	echo "place (beam, d0 = 8): $@"

$(OUT)/pilot_beam/pilot.json: $(OUT)/beam_coarse.tess $(OUT)/run_beam_irpp/summary.json $(MAT) $(BEAMCFG)
	$(RUN) $< --material $(MAT) --config $(BEAMCFG) -o $(OUT)/pilot_beam --set output.no_vtk=true --set gauge.0.radius=12 --pilot $(OUT)/run_beam_irpp --pilot-d0 4 > $(OUT)/pilot_beam.log
	echo "ldpm-run --pilot: $(OUT)/pilot_beam/zones.toml"

# A reduced Monte Carlo campaign (pipelines/campaign.mk): beams and cubes at a quarter of the
# seed's size, IRPP, PGGF-R with a = 1 and 3, PGGF-G in the seed's directions, 3 realizations
# each, and an 8-run sample-size study on the cube; statistics, tables and charts in
# $(OUT)/stats/. SPEED = 10 runs the loading 10× faster than the seed (a quick look: the
# values exercise the machinery, they are not the seed's results).
REPS ?= 3
GEOMETRIES ?= beam cube
A_VALUES ?= 1.0 3.0
SS_REPS ?= 8
SS_GEOMETRY ?= cube
SCALE ?= 0.25
D0 ?= 5
DA ?= 8
SPEED ?= 10
VTK ?= no
CURVE_EVERY ?= 50
include $(dir $(lastword $(MAKEFILE_LIST)))campaign.mk
