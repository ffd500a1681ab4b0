# A Monte Carlo campaign of LDPM simulations as a chain of file targets per realization:
#
#   field (rfgen) → particles (place) → tessellation (tessellate) → run directory (ldpm-run)
#   … all runs → statistics folder (mcstats)
#
# Included by pipelines/paper.mk (the seed's 600 simulations) and pipelines/demo.mk (a reduced
# campaign). Every product is a file, written atomically by the tools, so an interrupted
# campaign redoes only what is missing (`make -k` keeps going past a failed realization); with
# CHECKPOINT=10m an interrupted run resumes from its last checkpoint. Parallel with `make -j N`
# (each tool then runs on one thread unless THREADS is given). docs/pipelines.md has the whole
# story; `make -f pipelines/paper.mk help` lists the knobs.

CAMPAIGN_MK := $(lastword $(MAKEFILE_LIST))
ROOT ?= $(abspath $(dir $(CAMPAIGN_MK))..)
BIN ?= $(ROOT)/target/release
CONFIGS ?= $(ROOT)/pipelines/configs
OUT ?= out/campaign

RFGEN      ?= $(BIN)/rfgen
PLACE      ?= $(BIN)/place
TESSELLATE ?= $(BIN)/tessellate
LDPM_RUN   ?= $(BIN)/ldpm-run
MCSTATS    ?= $(BIN)/mcstats

# ---- what is run (these knobs add or remove targets; existing results stay valid) ----------
# Realizations per configuration (at least 2: a group of one run has no standard deviation).
REPS       ?= 20
GEOMETRIES ?= beam cylinder cube
SCHEMES    ?= irpp pggf-r pggf-g
# Spectral exponents a of PGGF-R.
A_VALUES   ?= 1.0 1.5 2.0 2.5 3.0 3.5
# PGGF-G gradient directions of the compression specimens and of the beam.
DIRECTIONS_COMPRESSION ?= Ax Tr
DIRECTIONS_BEAM        ?= Y+ Z+ Z-
# The sample-size study of the seed's §5.1: SS_REPS realizations (0 = none) of PGGF-G on
# SS_GEOMETRY with the gradient SS_DIRECTION, a group of its own.
SS_REPS      ?= 40
SS_GEOMETRY  ?= cylinder
SS_DIRECTION ?= Tr

# ---- how it is run (recorded in $(OUT)/campaign.knobs: changing one redoes the campaign) --
# Specimen size factor (1 = the seed's 400 × 100 × 100 beam, Ø150 × 300 cylinder, 150 cube).
SCALE      ?= 1
# Loading-rate factor (1 = the seed's 2, 5 and 8 mm/s). Above 1 only for tests and demos:
# it changes the dynamics of the explicit runs.
SPEED      ?= 1
# Smallest simulated and largest aggregate size, mm (the seed: 4 and 18).
D0         ?= 4
DA         ?= 18
# Field lattice points along the largest specimen dimension, and the rfgen spectrum
# convention (docs/VALIDATION.md: the seed's exponents behave like `power`).
FIELD_N    ?= 128
CONVENTION ?= power
# Campaign seed: every field and placement derives its own seed from it and its name.
SEED       ?= 2019
# no: the runs write no VTK snapshots.
VTK        ?= yes
# Steps between curve.csv rows (empty: the run config's).
CURVE_EVERY ?=
MIX        ?= $(CONFIGS)/mix/seed.toml
MATERIAL   ?= $(CONFIGS)/materials/seed.toml
# Multi-resolution beams (issue 18, docs/pipelines.md): ADAPTIVE=1 derives each beam from the
# fully fine beam of the same seed (`place coarsen`: the fine campaign's particles in the fine
# zones, so adaptive and fine campaigns pair realization by realization) with the zones of its
# specimen config (the zones' d0 become D0, their bounds scale with SCALE) and ADAPTIVE_D0
# elsewhere, and runs the coarse region elastic (ldpm-run's [zones] default) under its
# strength check. Cylinders and cubes stay fine everywhere: ldpm-run --pilot
# proposes the whole specimen for them (docs/ldpm-run.md "Pilot"). ADAPTIVE_D0: three times
# D0, at most two thirds of DA (so that the coarse region keeps a grading).
ADAPTIVE    ?= 0
ADAPTIVE_D0 ?= $(shell awk 'BEGIN{a = 3*$(D0); b = 2*$(DA)/3; print (a < b) ? a : b}')
SPEC_beam     ?= $(CONFIGS)/specimens/$(if $(filter 1,$(ADAPTIVE)),beam100x100x400_adaptive.toml,beam100x100x400.toml)
# the fully fine specimen a zoned beam is coarsened from
FINESPEC_beam ?= $(CONFIGS)/specimens/beam100x100x400.toml
SPEC_cylinder ?= $(CONFIGS)/specimens/cylinder150x300.toml
SPEC_cube     ?= $(CONFIGS)/specimens/cube150.toml
# Beams: rollers at full size; bearing strips below it, where a scaled roller bears on one or
# two surface nodes (runs/beam_bending_strips.toml says why).
RUNCFG_beam     ?= $(CONFIGS)/runs/$(if $(shell awk 'BEGIN{exit !($(SCALE) < 1)}' && echo small),beam_bending_strips.toml,beam_bending.toml)
RUNCFG_cylinder ?= $(CONFIGS)/runs/cylinder_compression.toml
RUNCFG_cube     ?= $(CONFIGS)/runs/cube_compression.toml
# Extra arguments of each tool.
PLACE_ARGS ?=
TESS_ARGS  ?=
RUN_ARGS   ?=
MCSTATS_ARGS ?=
# ldpm-run --checkpoint-every (e.g. 10m or 50000); a run interrupted after a checkpoint
# resumes from it.
CHECKPOINT ?=
# Threads per tool: all cores for a serial make, one under make -j (evaluated per recipe).
THREADS ?= $(if $(filter -j -j%,$(MAKEFLAGS)),1,0)

STAMP_KNOBS := SCALE SPEED D0 DA ADAPTIVE ADAPTIVE_D0 FIELD_N CONVENTION SEED VTK CURVE_EVERY MIX MATERIAL \
  SPEC_beam FINESPEC_beam SPEC_cylinder SPEC_cube RUNCFG_beam RUNCFG_cylinder RUNCFG_cube \
  PLACE_ARGS TESS_ARGS RUN_ARGS MCSTATS_ARGS

# Per geometry: the d0 given to place (a zoned beam's is the one outside its zones), extra run
# arguments (the yoke's support points of a zoned beam sit in the coarse region, whose surface
# nodes are ADAPTIVE_D0 apart) and tags.
ZONED_beam := $(filter 1,$(ADAPTIVE))
PLACE_D0 = $(if $(ZONED_$(1)),$(ADAPTIVE_D0),$(D0))
ZONE_RUN_ARGS = $(if $(ZONED_$(1)),--set gauge.0.radius=$(shell awk 'BEGIN{print 1.5*$(ADAPTIVE_D0)}'))
ZONE_TAGS = $(if $(ZONED_$(1)),--tag model=adaptive)

# The seed's loading (DESIGN.md axes) and the rfgen arguments of each gradient direction
# (docs/rfgen.md): Ax along the load (z), Tr transversal (x); beam Y+, Z+ (intensity grows
# in the direction the load acts, −z) and Z− (opposite).
TEST_beam := bending
TEST_cylinder := compression
TEST_cube := compression
GRAD_Ax := --axis z --sign +
GRAD_Tr := --axis x --sign +
GRAD_Yp := --axis y --sign +
GRAD_Zp := --axis z --sign -
GRAD_Zm := --axis z --sign +
grad_args = $(or $(GRAD_$(subst +,p,$(subst -,m,$(1)))),$(error unknown gradient direction '$(1)': use Ax, Tr, Y+, Z+ or Z-))
DIRECTIONS_OF = $(if $(filter bending,$(TEST_$(1))),$(DIRECTIONS_BEAM),$(DIRECTIONS_COMPRESSION))
# Field lattices: random fields on the seed's d × d × d box (FIELD_N³), gradients on the
# specimen's own box so that they run from 0 to 1 across it.
HALF_N    := $(shell expr $(FIELD_N) / 2)
QUARTER_N := $(shell expr $(FIELD_N) / 4)
GRID_beam     ?= $(FIELD_N),$(QUARTER_N),$(QUARTER_N)
GRID_cylinder ?= $(HALF_N),$(HALF_N),$(FIELD_N)
GRID_cube     ?= $(FIELD_N),$(FIELD_N),$(FIELD_N)

REP_IDS := $(shell seq -f %03g 1 $(REPS))
SS_IDS  := $(if $(filter-out 0,$(SS_REPS)),$(shell seq -f %03g 1 $(SS_REPS)))
# "007" → "7"
unpad = $(patsubst 0%,%,$(patsubst 0%,%,$(1)))
# A realization's seed: the CRC of "SEED/what", evaluated by the shell when the recipe runs.
seed_of = $$(printf '%s' '$(SEED)/$(1)' | cksum | cut -d' ' -f1)
# Resume a run from its checkpoint when the checkpoint is newer than the tessellation.
resumable = $(and $(wildcard $(1)/checkpoint.ckpt),$(shell test '$(1)/checkpoint.ckpt' -nt '$(2)' && echo yes))

# The run-config rewriter for SCALE, SPEED, VTK and CURVE_EVERY: `within` boxes,
# max_displacement, roller and gauge points (center, at, from) and lengths (radius, length,
# reach, contact_zone, midspan_band) scale with the specimen (a box axis that scaling makes
# narrower than 1.5·D0 is widened about its centre so that it still holds a row of surface
# nodes, and a gauge radius is kept at 1.5·D0 and a roller radius at 0.75·D0 at least for the
# same reason), velocity with
# SPEED, t_end with SCALE/SPEED, ramp with SCALE; VTK=no adds output.no_vtk.
define RUN_AWK
function num(x) { return sprintf("%.6g", x) }
function value_line(key, f,    rest, val) {
  rest = $$0; sub(/^[^=]*=[ \t]*/, "", rest)
  if (!match(rest, /^-?[0-9]+(\.[0-9]*)?([eE][-+]?[0-9]+)?/)) return 0
  val = substr(rest, 1, RLENGTH) + 0
  print key " = " num(val * f) substr(rest, RLENGTH + 1)
  return 1
}
/^[ \t]*\[/ { table = $$0; gsub(/[ \t\[\]]/, "", table) }
/^[ \t]*\[output\]/ { print; if (vtk == "no") print "no_vtk = true"; if (every != "") print "curve_every = " every; seen_output = 1; next }
table == "output" && /^[ \t]*(no_vtk|curve_every)[ \t]*=/ {
  k = $$0; sub(/[ \t]*=.*/, "", k); gsub(/[ \t]/, "", k)
  if ((k == "no_vtk" && vtk == "no") || (k == "curve_every" && every != "")) next
}
/^[ \t]*within[ \t]*=/ {
  line = $$0; out = ""; n = 0
  while (match(line, /-?[0-9]+(\.[0-9]*)?([eE][-+]?[0-9]+)?/)) {
    pre[n] = substr(line, 1, RSTART - 1); v[n] = substr(line, RSTART, RLENGTH) + 0; n++
    line = substr(line, RSTART + RLENGTH)
  }
  if (n == 6) {
    for (i = 0; i < 3; i++) {
      lo = v[i] * s; hi = v[i + 3] * s
      if (hi - lo < wmin && v[i + 3] - v[i] >= wmin) { c = 0.5 * (lo + hi); lo = c - 0.5 * wmin; hi = c + 0.5 * wmin }
      v[i] = lo; v[i + 3] = hi
    }
  } else { for (i = 0; i < n; i++) v[i] *= s }
  for (i = 0; i < n; i++) out = out pre[i] num(v[i])
  print out line; next
}
/^[ \t]*(center|at|from)[ \t]*=/ {
  line = $$0; key = line; sub(/[ \t]*=.*/, "", key); out = key " ="; sub(/^[^=]*=/, "", line)
  while (match(line, /-?[0-9]+(\.[0-9]*)?([eE][-+]?[0-9]+)?/)) {
    out = out substr(line, 1, RSTART - 1) num(substr(line, RSTART, RLENGTH) * s)
    line = substr(line, RSTART + RLENGTH)
  }
  print out line; next
}
/^[ \t]*radius[ \t]*=/ && (table == "gauge" || table == "roller") {
  rest = $$0; sub(/^[^=]*=[ \t]*/, "", rest)
  if (match(rest, /^-?[0-9]+(\.[0-9]*)?([eE][-+]?[0-9]+)?/)) {
    val = substr(rest, 1, RLENGTH) * s; lo = (table == "gauge") ? wmin : wmin / 2; if (val < lo) val = lo
    print "radius = " num(val) substr(rest, RLENGTH + 1); next
  }
}
/^[ \t]*(radius|length|reach|contact_zone|midspan_band)[ \t]*=/ {
  k = $$0; sub(/[ \t]*=.*/, "", k); gsub(/[ \t]/, "", k)
  if (value_line(k, s)) next
}
/^[ \t]*velocity[ \t]*=/ { if (value_line("velocity", sp)) next }
/^[ \t]*max_displacement[ \t]*=/ { if (value_line("max_displacement", s)) next }
/^[ \t]*t_end[ \t]*=/ { if (value_line("t_end", s / sp)) next }
/^[ \t]*ramp[ \t]*=/ { if (value_line("ramp", s)) next }
{ print }
END { if (!seen_output && (vtk == "no" || every != "")) { print "[output]"; if (vtk == "no") print "no_vtk = true"; if (every != "") print "curve_every = " every } }
endef
# The specimen rewriter for SCALE: every length of the [specimen] table and the bounds of
# each [[zone]], whose d0 becomes zd0.
define SPECIMEN_AWK
/^[ \t]*\[/ { table = $$0; gsub(/[ \t\[\]]/, "", table) }
table == "zone" && /^[ \t]*d0[ \t]*=/ { print "d0 = " zd0; next }
table == "zone" && /^[ \t]*[xyz][ \t]*=/ {
  line = $$0; key = line; sub(/[ \t]*=.*/, "", key); out = key " ="; sub(/^[^=]*=/, "", line)
  while (match(line, /-?[0-9]+(\.[0-9]*)?([eE][-+]?[0-9]+)?/)) {
    out = out substr(line, 1, RSTART - 1) sprintf("%.6g", substr(line, RSTART, RLENGTH) * s)
    line = substr(line, RSTART + RLENGTH)
  }
  print out line; next
}
/^[ \t]*(edge|lx|ly|lz|diameter|height)[ \t]*=/ {
  k = $$0; sub(/[ \t]*=.*/, "", k); gsub(/[ \t]/, "", k)
  rest = $$0; sub(/^[^=]*=[ \t]*/, "", rest)
  if (match(rest, /^-?[0-9]+(\.[0-9]*)?([eE][-+]?[0-9]+)?/)) {
    print k " = " sprintf("%.6g", (substr(rest, 1, RLENGTH) + 0) * s) substr(rest, RLENGTH + 1); next
  }
}
{ print }
endef
export RUN_AWK SPECIMEN_AWK

.DELETE_ON_ERROR:
# Every target of this file starts with `campaign` (or is a file under $(OUT)), so that it can
# be included next to other rules (pipelines/demo.mk); paper.mk adds short aliases.
.PHONY: campaign campaign-runs campaign-fields campaign-particles campaign-tessellations \
  campaign-prepare campaign-stats campaign-study-stats campaign-list-runs campaign-list-missing \
  campaign-count campaign-help FORCE

campaign: campaign-stats campaign-study-stats

# ---- knobs stamp: rewritten only when a knob changed (then everything depends on a newer
# file and is redone); when the knobs are unchanged it has no prerequisite, so `make -q` and
# `make -n` see a finished campaign as finished.
STAMP := $(OUT)/campaign.knobs
KNOBS_NOW := $(strip $(foreach k,$(STAMP_KNOBS),$(k)=$(strip $($(k)));))
KNOBS_OLD := $(strip $(file <$(STAMP)))
ifeq ($(KNOBS_NOW),$(KNOBS_OLD))
STAMP_PREREQ :=
else
STAMP_PREREQ := FORCE
endif
$(STAMP): $(STAMP_PREREQ)
	@mkdir -p $(@D)
	@printf '%s\n' '$(subst ','"'"',$(KNOBS_NOW))' > $@.$$$$.tmp && mv $@.$$$$.tmp $@
FORCE:

# ---- per geometry: scaled configs and the shared gradient fields
define GEOMETRY
$(OUT)/configs/$(1).specimen.toml: $(SPEC_$(1)) $(STAMP)
	@mkdir -p $$(@D)
	awk -v s=$(SCALE) -v zd0=$(D0) "$$$$SPECIMEN_AWK" $$< > $$@.$$$$$$$$.tmp && mv $$@.$$$$$$$$.tmp $$@
ifeq ($(ZONED_$(1)),1)
$(OUT)/configs/$(1).fine.toml: $(FINESPEC_$(1)) $(STAMP)
	@mkdir -p $$(@D)
	awk -v s=$(SCALE) -v zd0=$(D0) "$$$$SPECIMEN_AWK" $$< > $$@.$$$$$$$$.tmp && mv $$@.$$$$$$$$.tmp $$@
endif
$(OUT)/configs/$(1).run.toml: $(RUNCFG_$(1)) $(STAMP)
	@mkdir -p $$(@D)
	awk -v s=$(SCALE) -v sp=$(SPEED) -v wmin=$$$$(awk 'BEGIN{print 1.5*$(D0)}') -v vtk=$(VTK) -v every=$(CURVE_EVERY) "$$$$RUN_AWK" $$< > $$@.$$$$$$$$.tmp && mv $$@.$$$$$$$$.tmp $$@
endef

# A gradient field $(2) on geometry $(1), shared by the realizations of PGGF-G.
define GRADIENT_FIELD
$(OUT)/fields/$(1)/pggf-g_$(2).field: $(STAMP)
	@mkdir -p $$(@D)
	$(RFGEN) gradient --shape $(GRID_$(1)) $(call grad_args,$(2)) -q --threads $$(THREADS) -o $$@
endef

# ---- one realization: $(1) geometry, $(2) variant, $(3) realization (001), $(4) scheme tag,
# $(5) governing field (empty for IRPP), $(6) extra tags
define REALIZATION
ifeq ($(ZONED_$(1)),1)
# a zoned geometry: the fully fine set of the seed, then `place coarsen` with the zones
$(OUT)/particles/$(1)/$(2)/r$(3).particles: $(OUT)/configs/$(1).specimen.toml $(OUT)/configs/$(1).fine.toml $(MIX) $(5) $(STAMP)
	@mkdir -p $$(@D)
	$(PLACE) --config $(OUT)/configs/$(1).fine.toml --config $(MIX) --d0 $(D0) --da $(DA) --scheme $(if $(5),pggf --field $(5),irpp) --seed $$(call seed_of,place/$(1)/$(2)/$(3)) -q --threads $$(THREADS) $(PLACE_ARGS) -o $$@.fine > $$@.log && $(PLACE) coarsen $$@.fine --config $(OUT)/configs/$(1).fine.toml --config $(MIX) --config $(OUT)/configs/$(1).specimen.toml --d0 $(call PLACE_D0,$(1)) --da $(DA) -q --threads $$(THREADS) -o $$@ >> $$@.log && rm -f $$@.fine
else
$(OUT)/particles/$(1)/$(2)/r$(3).particles: $(OUT)/configs/$(1).specimen.toml $(MIX) $(5) $(STAMP)
	@mkdir -p $$(@D)
	$(PLACE) --config $(OUT)/configs/$(1).specimen.toml --config $(MIX) --d0 $(call PLACE_D0,$(1)) --da $(DA) --scheme $(if $(5),pggf --field $(5),irpp) --seed $$(call seed_of,place/$(1)/$(2)/$(3)) -q --threads $$(THREADS) $(PLACE_ARGS) -o $$@ > $$@.log
endif
$(OUT)/tess/$(1)/$(2)/r$(3).tess: $(OUT)/particles/$(1)/$(2)/r$(3).particles
	@mkdir -p $$(@D)
	$(TESSELLATE) $$< -o $$@ -q --threads $$(THREADS) $(TESS_ARGS) > $$@.log
$(OUT)/runs/$(1)/$(2)/r$(3)/summary.json: $(OUT)/tess/$(1)/$(2)/r$(3).tess $(OUT)/configs/$(1).run.toml $(MATERIAL)
	@mkdir -p $$(@D)
	$(LDPM_RUN) $$(if $$(call resumable,$$(@D),$$<),--restart $$(@D),$$< --material $(MATERIAL) --config $(OUT)/configs/$(1).run.toml -o $$(@D) --tag geometry=$(1) --tag scheme=$(4) $(6) $(call ZONE_TAGS,$(1)) --tag realization=$(call unpad,$(3)) $(call ZONE_RUN_ARGS,$(1))) -q --threads $$(THREADS) $(if $(CHECKPOINT),--checkpoint-every $(CHECKPOINT)) $(RUN_ARGS)
endef

# A random field per PGGF-R realization (the seed's d × d × d box).
define RANDOM_FIELD
$(OUT)/fields/$(1)/pggf-r_a$(2)/r$(3).field: $(STAMP)
	@mkdir -p $$(@D)
	$(RFGEN) random --n $(FIELD_N) --a $(2) --convention $(CONVENTION) --seed $$(call seed_of,field/$(1)/$(2)/$(3)) -q --threads $$(THREADS) -o $$@
endef

MAIN_RUNS :=
STUDY_RUNS :=
RANDOM_FIELDS :=
GRADIENT_FIELDS :=
SS_FIELD := $(OUT)/fields/$(SS_GEOMETRY)/pggf-g_$(SS_DIRECTION).field

CAMPAIGN_GEOMETRIES := $(sort $(GEOMETRIES) $(if $(SS_IDS),$(SS_GEOMETRY)))
$(foreach g,$(CAMPAIGN_GEOMETRIES),$(eval $(call GEOMETRY,$(g)))\
  $(foreach d,$(sort $(call DIRECTIONS_OF,$(g)) $(if $(filter $(g),$(SS_GEOMETRY)),$(SS_DIRECTION))),\
    $(eval $(call GRADIENT_FIELD,$(g),$(d)))))

$(foreach g,$(GEOMETRIES),\
  $(if $(filter irpp,$(SCHEMES)),$(foreach r,$(REP_IDS),\
    $(eval $(call REALIZATION,$(g),irpp,$(r),irpp,,))\
    $(eval MAIN_RUNS += $(OUT)/runs/$(g)/irpp/r$(r)/summary.json)))\
  $(if $(filter pggf-r,$(SCHEMES)),$(foreach a,$(A_VALUES),$(foreach r,$(REP_IDS),\
    $(eval $(call RANDOM_FIELD,$(g),$(a),$(r)))\
    $(eval RANDOM_FIELDS += $(OUT)/fields/$(g)/pggf-r_a$(a)/r$(r).field)\
    $(eval $(call REALIZATION,$(g),pggf-r_a$(a),$(r),pggf-r,$(OUT)/fields/$(g)/pggf-r_a$(a)/r$(r).field,--tag a=$(a)))\
    $(eval MAIN_RUNS += $(OUT)/runs/$(g)/pggf-r_a$(a)/r$(r)/summary.json))))\
  $(if $(filter pggf-g,$(SCHEMES)),$(foreach d,$(call DIRECTIONS_OF,$(g)),\
    $(eval GRADIENT_FIELDS += $(OUT)/fields/$(g)/pggf-g_$(d).field)\
    $(foreach r,$(REP_IDS),\
      $(eval $(call REALIZATION,$(g),pggf-g_$(d),$(r),pggf-g,$(OUT)/fields/$(g)/pggf-g_$(d).field,--tag direction=$(d)))\
      $(eval MAIN_RUNS += $(OUT)/runs/$(g)/pggf-g_$(d)/r$(r)/summary.json)))))

# The sample-size study: SS_REPS realizations of PGGF-G (the seed: 40 cylinders, gradient
# transversal to the load), a group of its own (tag study=sample-size).
$(foreach r,$(SS_IDS),\
  $(eval $(call REALIZATION,$(SS_GEOMETRY),study_pggf-g_$(SS_DIRECTION),$(r),pggf-g,$(SS_FIELD),--tag direction=$(SS_DIRECTION) --tag study=sample-size))\
  $(eval STUDY_RUNS += $(OUT)/runs/$(SS_GEOMETRY)/study_pggf-g_$(SS_DIRECTION)/r$(r)/summary.json))
GRADIENT_FIELDS := $(sort $(GRADIENT_FIELDS) $(if $(SS_IDS),$(SS_FIELD)))

ALL_RUNS := $(MAIN_RUNS) $(STUDY_RUNS)
CONFIG_FILES := $(foreach g,$(CAMPAIGN_GEOMETRIES),$(OUT)/configs/$(g).specimen.toml $(OUT)/configs/$(g).run.toml)

# ---- statistics: the campaign (Table 3, Figures 5, 6, 9) and the sample-size study (Figure 8)
campaign-stats: $(if $(MAIN_RUNS),$(OUT)/stats/stats.json)
campaign-study-stats: $(if $(STUDY_RUNS),$(OUT)/stats/sample-size/stats.json)

$(OUT)/stats/stats.json: $(MAIN_RUNS) $(STAMP)
	$(MCSTATS) $(patsubst %/summary.json,%,$(MAIN_RUNS)) -o $(@D) -q --threads $(THREADS) $(MCSTATS_ARGS)

$(OUT)/stats/sample-size/stats.json: $(STUDY_RUNS) $(STAMP)
	$(MCSTATS) $(patsubst %/summary.json,%,$(STUDY_RUNS)) -o $(@D) --subsample -q --threads $(THREADS) $(MCSTATS_ARGS)

# ---- stages and listings
campaign-runs: $(ALL_RUNS)
campaign-fields: $(RANDOM_FIELDS) $(GRADIENT_FIELDS)
campaign-particles: $(patsubst $(OUT)/runs/%/summary.json,$(OUT)/particles/%.particles,$(ALL_RUNS))
campaign-tessellations: $(patsubst $(OUT)/runs/%/summary.json,$(OUT)/tess/%.tess,$(ALL_RUNS))
# What a cluster job array needs built once before its tasks start (shared by many tasks).
campaign-prepare: $(STAMP) $(CONFIG_FILES) $(GRADIENT_FIELDS)

# `make -f pipelines/paper.mk campaign-print-OUT` prints a variable (the Slurm scripts use it).
campaign-print-%:
	@echo '$(subst ','"'"',$($*))'

campaign-list-runs:
	@$(foreach t,$(ALL_RUNS),echo '$(t)';)
campaign-list-missing:
	@$(foreach t,$(ALL_RUNS),test -f '$(t)' || echo '$(t)';)
campaign-count:
	@echo "runs: $(words $(ALL_RUNS)) ($(words $(MAIN_RUNS)) campaign + $(words $(STUDY_RUNS)) sample-size study); random fields: $(words $(RANDOM_FIELDS)); gradient fields: $(words $(GRADIENT_FIELDS)); done: $(words $(wildcard $(ALL_RUNS)))"

campaign-help:
	@echo "targets: campaign (runs + statistics), campaign-{runs,fields,particles,tessellations,prepare,stats,study-stats,list-runs,list-missing,count,print-VAR}"
	@echo "selection: REPS=$(REPS) GEOMETRIES='$(GEOMETRIES)' SCHEMES='$(SCHEMES)' A_VALUES='$(A_VALUES)'"
	@echo "           DIRECTIONS_COMPRESSION='$(DIRECTIONS_COMPRESSION)' DIRECTIONS_BEAM='$(DIRECTIONS_BEAM)' SS_REPS=$(SS_REPS) SS_GEOMETRY=$(SS_GEOMETRY) SS_DIRECTION=$(SS_DIRECTION)"
	@echo "physics:   SCALE=$(SCALE) SPEED=$(SPEED) D0=$(D0) DA=$(DA) ADAPTIVE=$(ADAPTIVE) ADAPTIVE_D0=$(ADAPTIVE_D0) FIELD_N=$(FIELD_N) CONVENTION=$(CONVENTION) SEED=$(SEED) VTK=$(VTK) CURVE_EVERY=$(CURVE_EVERY)"
	@echo "files:     OUT=$(OUT) BIN=$(BIN) MIX=$(MIX) MATERIAL=$(MATERIAL)"
	@echo "extra:     PLACE_ARGS TESS_ARGS RUN_ARGS MCSTATS_ARGS CHECKPOINT=$(CHECKPOINT) THREADS"
	@echo "see docs/pipelines.md"
