# Speed against accuracy (issue 9, issue 18): seven studies, each varying one knob, every case a
# directory with a case.json (pipelines/accuracy/case.sh) and the tools' JSON outputs; then
# mcstats-accuracy tabulates the error against the reference setting and charts it against
# the cost (docs/ACCURACY.md has the results and the recommended settings).
#
#   make accuracy                 reduced size (50 mm cube, 40×40×160 beam): ~25 min here
#   make accuracy FULL=1          full size (the seed's 150 mm cube and 100×100×400 beam):
#                                 hours; the same studies with the seed's d_a = 18 mm
#   make -f pipelines/accuracy.mk timestep   one study (timestep massscale rate
#                                 resolution placement fields zoning), then `report`
#
# Every case is a file target, so an interrupted run redoes only what is missing. Cases
# run one after another (timings are the data: do not use -j, and keep the machine idle).

ACC_MK := $(lastword $(MAKEFILE_LIST))
ROOT ?= $(abspath $(dir $(ACC_MK))..)
BIN ?= $(ROOT)/target/release
CONFIGS ?= $(ROOT)/pipelines/configs
OUT ?= out/accuracy
FULL ?= 0
THREADS ?= 0

CASE := sh $(ROOT)/pipelines/accuracy/case.sh
RFGEN := $(BIN)/rfgen
MMED := $(BIN)/mmed
PLACE := $(BIN)/place
TESS := $(BIN)/tessellate
RUN := $(BIN)/ldpm-run
ACC := $(BIN)/mcstats-accuracy
MAT := $(CONFIGS)/materials/seed.toml
SPEC := $(CONFIGS)/accuracy/studies.toml

ifeq ($(FULL),1)
CUBE_SPEC := $(CONFIGS)/specimens/cube150.toml
BEAM_SPEC := $(CONFIGS)/specimens/beam100x100x400.toml
CUBE_RUN := $(CONFIGS)/runs/cube_compression.toml
BEAM_RUN := $(CONFIGS)/runs/beam_bending.toml
# the quick-look base of studies 1, 2, 4 (study 3 varies it)
BASE_RATE := 10
D0_CUBE := 12 8 6 4
D0_BEAM := 12 8 6 4
REALIZATIONS := 1 2 3
FIELD_N := 128 256 512 1024 2048
PLACE_SPEC := $(CONFIGS)/specimens/cube150.toml
# 7. zoning: fine half-widths about mid-span (the largest: the whole beam fine), the d0
# outside the zones, the support boxes (x0 x1 z1 of each), the yoke's radius
ZONE_W := 25 50 75 200
ZONE_RUN := $(BEAM_RUN)
ZONE_MID := 200
ZONE_COARSE := 12
ZONE_SUPPORTS := 35 65 20 335 365 20
ZONE_GAUGE := 16
# the seed rate with mass ×16 (docs/VALIDATION.md's seed-size beam runs): at rate ×10 the seed
# beam's start-up is dynamic (a zoned beam: kinetic energy 32 % of the external work before a
# 3 kN transient peak, failed by the KE check)
ZONE_SETTINGS := --set loading.rate_scale=1 --set time.mass_scaling=16
else
CUBE_SPEC := $(CONFIGS)/specimens/demo_cube50.toml
BEAM_SPEC := $(CONFIGS)/specimens/demo_beam40x40x160.toml
CUBE_RUN := $(CONFIGS)/runs/demo_cube_compression.toml
BEAM_RUN := $(CONFIGS)/runs/demo_beam_bending.toml
BASE_RATE := 10
D0_CUBE := 8 6 5 4
D0_BEAM := 8 6 4
REALIZATIONS := 1 2 3
FIELD_N := 64 128 256 512 1024
PLACE_SPEC := $(CONFIGS)/specimens/demo_cube50.toml
ZONE_W := 10 20 30 80
# on strips: on the demo beam's rollers the fine beam itself fails at its pinned support in
# two of five realizations (docs/ACCURACY.md, study 7)
ZONE_RUN := $(CONFIGS)/runs/demo_beam_bending_strips.toml
ZONE_MID := 80
ZONE_COARSE := 8
ZONE_SUPPORTS := 14 26 8 134 146 8
ZONE_GAUGE := 12
endif
ZONE_REPS := 1 2 3 4 5
ZONE_SETTINGS ?=

# the common run settings: quick-look rate, the power-iteration step, stop at 90 % past the
# peak (the costs are wall time to the peak), no VTK
COMMON := -m $(MAT) -q --threads $(THREADS) --set loading.rate_scale=$(BASE_RATE) \
  --set time.estimate=power --set end.post_peak_fraction=0.9 --set output.no_vtk=true

SAFETY := 0.3 0.5 0.7 0.9 1.0
# fixed steps beyond the stable limit, in units of the power-iteration estimate
BEYOND := 1.5 3.0
GERSHGORIN_SAFETY := 0.5 0.9 1.0
MASS := 1 4 16 64 256
SELECTIVE := 1.5 2 4 16
RATES := 1 2 4 8 16
GAPS := 0.05 0.1 0.2 0.3
ATTEMPTS := 10 100 1000 10000 100000
FIELD_REPS := $(shell seq 1 16)
PLACE_REPS := 1 2 3

# $(call json_num,KEY,FILE): the shell command substitution giving the number after "KEY":
# in a pretty-printed JSON file (the stable steps of a finished run's summary.json)
json_num = $$(sed -n 's/.*"$(1)": *\([0-9.eE+-]*\).*/\1/p' $(2) | head -n 1)

.PHONY: all report timestep massscale rate resolution placement fields zoning
all: report

# ---- shared inputs ------------------------------------------------------------------------
$(OUT)/inputs/cube.tess:
	@mkdir -p $(OUT)/inputs
	$(PLACE) -c $(CUBE_SPEC) --seed 1 -q -o $(OUT)/inputs/cube.particles > /dev/null
	$(TESS) $(OUT)/inputs/cube.particles -o $@ -q > /dev/null

# ---- 1. time step --------------------------------------------------------------------------
TS_CASES := $(foreach s,$(SAFETY),$(OUT)/cases/timestep/power_$(s)/case.json) \
  $(foreach s,$(GERSHGORIN_SAFETY),$(OUT)/cases/timestep/gershgorin_$(s)/case.json) \
  $(foreach s,$(BEYOND),$(OUT)/cases/timestep/fixed_$(s)/case.json)
timestep: $(TS_CASES)

$(OUT)/cases/timestep/power_%/case.json: $(OUT)/inputs/cube.tess
	$(CASE) $(@D) $* power 1 $(RUN) $< -c $(CUBE_RUN) $(COMMON) --set time.safety=$* -o $(@D)

$(OUT)/cases/timestep/gershgorin_%/case.json: $(OUT)/inputs/cube.tess
	$(CASE) $(@D) $* gershgorin 1 $(RUN) $< -c $(CUBE_RUN) $(COMMON) --set time.estimate=gershgorin --set time.safety=$* -o $(@D)

# beyond the limit: a fixed dt = factor × the power-iteration estimate (read from the
# safety-0.9 case); the run must stop itself (exit 1)
$(OUT)/cases/timestep/fixed_%/case.json: $(OUT)/cases/timestep/power_0.9/case.json
	dt=$(call json_num,stable_power_iteration_s,$(OUT)/cases/timestep/power_0.9/summary.json); \
	dt=$$(awk -v d=$$dt -v f=$* 'BEGIN { printf "%.6e", d * f }'); \
	$(CASE) $(@D) $* "fixed dt" 1 $(RUN) $(OUT)/inputs/cube.tess -c $(CUBE_RUN) $(COMMON) --set time.dt=$$dt --force-dt -o $(@D)

# ---- 2. mass scaling -------------------------------------------------------------------------
MS_CASES := $(foreach m,$(MASS),$(OUT)/cases/massscale/uniform_$(m)/case.json) \
  $(foreach m,$(SELECTIVE),$(OUT)/cases/massscale/selective_$(m)/case.json)
massscale: $(MS_CASES)

$(OUT)/cases/massscale/uniform_%/case.json: $(OUT)/inputs/cube.tess
	$(CASE) $(@D) $* uniform 1 $(RUN) $< -c $(CUBE_RUN) $(COMMON) --set time.mass_scaling=$* -o $(@D)

# selective: the DOFs whose Gershgorin bound needs a step below target_dt = sqrt(factor) ×
# the unscaled Gershgorin step get the mass that step needs (x = factor)
$(OUT)/cases/massscale/selective_%/case.json: $(OUT)/cases/massscale/uniform_1/case.json
	dt=$(call json_num,stable_gershgorin_s,$(OUT)/cases/massscale/uniform_1/summary.json); \
	dt=$$(awk -v d=$$dt -v f=$* 'BEGIN { printf "%.6e", d * sqrt(f) }'); \
	$(CASE) $(@D) $* selective 1 $(RUN) $(OUT)/inputs/cube.tess -c $(CUBE_RUN) $(COMMON) --set time.target_dt=$$dt -o $(@D)

# ---- 3. loading rate -------------------------------------------------------------------------
RATE_CASES := $(foreach r,$(RATES),$(OUT)/cases/rate/x$(r)/case.json)
rate: $(RATE_CASES)

$(OUT)/cases/rate/x%/case.json: $(OUT)/inputs/cube.tess
	$(CASE) $(@D) $* cube 1 $(RUN) $< -c $(CUBE_RUN) $(COMMON) --set loading.rate_scale=$* -o $(@D)

# ---- 4. resolution: d0, several realizations, cube and beam ----------------------------------
RES_CUBE := $(foreach d,$(D0_CUBE),$(foreach r,$(REALIZATIONS),$(OUT)/cases/resolution_cube/d$(d)_r$(r)/case.json))
RES_BEAM := $(foreach d,$(D0_BEAM),$(foreach r,$(REALIZATIONS),$(OUT)/cases/resolution_beam/d$(d)_r$(r)/case.json))
resolution: $(RES_CUBE) $(RES_BEAM)

# d<d0>_r<realization>: the specimen placed with that d0 and seed, tessellated, run
define resolution_rule
$(OUT)/cases/resolution_$(1)/d%/case.json:
	@mkdir -p $$(@D)
	d0=$$$$(echo $$* | sed 's/_r.*//'); r=$$$$(echo $$* | sed 's/.*_r//'); \
	$(CASE) $$(@D) $$$$d0 $(1) $$$$r sh -c "$(PLACE) -c $(2) --d0 $$$$d0 --seed $$$$r -q -o $$(@D)/s.particles --report $$(@D)/place.json > /dev/null && $(TESS) $$(@D)/s.particles -o $$(@D)/s.tess -q > /dev/null && $(RUN) $$(@D)/s.tess -c $(3) $(COMMON) -o $$(@D) && rm -f $$(@D)/s.tess"
endef
$(eval $(call resolution_rule,cube,$(CUBE_SPEC),$(CUBE_RUN)))
$(eval $(call resolution_rule,beam,$(BEAM_SPEC),$(BEAM_RUN)))

# ---- 5. placement: reachable volume fraction vs gap factor and attempt budget ---------------
# aggregate fraction 0.99 (near the largest target), kept partial: the fraction reached at the jam
PL_CASES := $(foreach g,$(GAPS),$(foreach a,$(ATTEMPTS),$(foreach r,$(PLACE_REPS),$(OUT)/cases/placement/g$(g)_a$(a)_r$(r)/case.json)))
placement: $(PL_CASES)

$(OUT)/cases/placement/g%/case.json:
	@mkdir -p $(@D)
	g=$$(echo $* | sed 's/_a.*//'); a=$$(echo $* | sed 's/.*_a//; s/_r.*//'); r=$$(echo $* | sed 's/.*_r//'); \
	$(CASE) $(@D) $$a "δ_s = $$g" $$r sh -c "$(PLACE) -c $(PLACE_SPEC) --aggregate-fraction 0.99 --gap-factor $$g --max-attempts $$a --allow-partial --seed $$r -q --threads 1 -o $(@D)/p.particles --report $(@D)/place.json && rm -f $(@D)/p.particles"

# ---- 6. fields: lattice resolution vs spectral slope and RAL ---------------------------------
FIELD_CASES := $(foreach n,$(FIELD_N),$(foreach r,$(FIELD_REPS),$(OUT)/cases/fields/n$(n)_r$(r)/case.json))
fields: $(FIELD_CASES)

$(OUT)/cases/fields/n%/case.json:
	@mkdir -p $(@D)
	n=$$(echo $* | sed 's/_r.*//'); r=$$(echo $* | sed 's/.*_r//'); \
	$(CASE) $(@D) $$n "a = 3 (power)" $$r sh -c "$(RFGEN) random --dim 2 --n $$n --a 3 --convention power --seed $$r -q --threads 1 -o $(@D)/f.field && $(RFGEN) spectrum $(@D)/f.field --json > $(@D)/spectrum.json && $(MMED) measure $(@D)/f.field --size 150 -q -o $(@D)/mmed.json && rm -f $(@D)/f.field"

# ---- 7. zoning: the beam fine only within a half-width of mid-span and over its supports,
# coarse and elastic elsewhere (issue 18), against the whole beam fine. Paired: each seed's
# fully fine set is placed once; its fine case runs it, and the zoned cases `place coarsen`
# it, so the fine zones hold the same particles in every model of a seed. The beams' own
# post-peak stop (70 %): a zoned beam's start-up transient dips by over 10 %
ZONE_CASES := $(foreach w,$(ZONE_W),$(foreach r,$(ZONE_REPS),$(OUT)/cases/zoning/w$(w)_r$(r)/case.json))
zoning: $(ZONE_CASES)

ZONE_WHOLE := $(lastword $(ZONE_W))
ZONE_FINE = $(OUT)/cases/zoning/fine_r$(1).particles
# kept: make would delete them as intermediates of the case rules, and a later run with more
# half-widths would place them again
.PRECIOUS: $(OUT)/cases/zoning/fine_r%.particles
$(OUT)/cases/zoning/fine_r%.particles:
	@mkdir -p $(@D)
	$(PLACE) -c $(BEAM_SPEC) --seed $* -q -o $@ --report $(@:.particles=.json) > /dev/null

.SECONDEXPANSION:
$(OUT)/cases/zoning/w%/case.json: $$(call ZONE_FINE,$$(lastword $$(subst _r, ,$$*)))
	@mkdir -p $(@D)
	w=$$(echo $* | sed 's/_r.*//'); r=$$(echo $* | sed 's/.*_r//'); fine=$<; \
	if [ $$w = $(ZONE_WHOLE) ]; then series=fine; \
	  cp $${fine%.particles}.json $(@D)/place.json; \
	  make_set="ln -sf $(abspath $<) $(@D)/s.particles"; \
	else series=zoned; \
	  set -- $(ZONE_SUPPORTS); \
	  printf '[grading]\nd0 = %s\n\n[[zone]]\nname = "fine"\nd0 = %s\nx = [%s, %s]\n\n[[zone]]\nname = "support-left"\nd0 = %s\nx = [%s, %s]\nz = [0.0, %s]\n\n[[zone]]\nname = "support-right"\nd0 = %s\nx = [%s, %s]\nz = [0.0, %s]\n' \
	    $(ZONE_COARSE) 4.0 $$(($(ZONE_MID) - w)) $$(($(ZONE_MID) + w)) 4.0 $$1 $$2 $$3 4.0 $$4 $$5 $$6 > $(@D)/zones.toml; \
	  make_set="$(PLACE) coarsen $< -c $(BEAM_SPEC) -c $(@D)/zones.toml -q -o $(@D)/s.particles --report $(@D)/place.json"; fi; \
	$(CASE) $(@D) $$w $$series $$r sh -c "$$make_set > /dev/null && $(TESS) $(@D)/s.particles -o $(@D)/s.tess -q > /dev/null && $(RUN) $(@D)/s.tess -c $(ZONE_RUN) $(COMMON) --set gauge.0.radius=$(ZONE_GAUGE) --set end.post_peak_fraction=0.7 $(ZONE_SETTINGS) -o $(@D) && rm -f $(@D)/s.tess $(@D)/s.particles"

# ---- report ------------------------------------------------------------------------------------
report: $(TS_CASES) $(MS_CASES) $(RATE_CASES) $(RES_CUBE) $(RES_BEAM) $(PL_CASES) $(FIELD_CASES) $(ZONE_CASES)
	$(ACC) --spec $(SPEC) --cases $(OUT)/cases -o $(OUT)/report
	@echo "accuracy: tables and charts in $(OUT)/report/ (accuracy.md)"
