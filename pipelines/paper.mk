# The seed's Monte Carlo campaign (Podroužek et al. 2019, §4–§6): 600 LDPM simulations.
#
#   beam (three-point bending), cylinder and cube (compression), each with
#     IRPP, PGGF-R with a = 1.0, 1.5, …, 3.5, and PGGF-G (compression: Ax, Tr; beam: Y+, Z+, Z−),
#     20 realizations per configuration                          (200 + 180 + 180 = 560 runs)
#   + the sample-size study: 40 cylinders with the gradient transversal to the load (40 runs)
#   → out/paper/stats/ (Table 3, Figures 5, 6, 9) and out/paper/stats/sample-size/ (Figure 8)
#
#   make -f pipelines/paper.mk -j 8                 # the whole campaign (needs a cluster's worth of time)
#   make -f pipelines/paper.mk -n | grep -c ldpm-run  # 600
#   make -f pipelines/paper.mk count                # what is planned and done
#   make -f pipelines/paper.mk REPS=3 GEOMETRIES=cube SCALE=0.3 SS_REPS=0 -j 2  # a reduced one
#   pipelines/slurm/submit.sh -- REPS=20            # the same targets as a Slurm job array
#
# Each realization is a chain of file targets (field → particles → tessellation → run), so an
# interrupted campaign redoes only the missing targets. Knobs and targets: docs/pipelines.md,
# or `make -f pipelines/paper.mk help`.

OUT ?= out/paper

.DEFAULT_GOAL := campaign
include $(dir $(lastword $(MAKEFILE_LIST)))campaign.mk

# Short names for the campaign's targets.
.PHONY: help runs fields particles tessellations prepare stats study-stats list-runs list-missing count
help: campaign-help
	@echo "paper.mk aliases: runs fields particles tessellations prepare stats study-stats list-runs list-missing count"
runs: campaign-runs
fields: campaign-fields
particles: campaign-particles
tessellations: campaign-tessellations
prepare: campaign-prepare
stats: campaign-stats
study-stats: campaign-study-stats
list-runs: campaign-list-runs
list-missing: campaign-list-missing
count: campaign-count
