# Two commands do all set-up on a fresh machine (see README): `make tune` and `make test`.
SHELL := /bin/bash
VENV := .venv
BIN := $(VENV)/bin
# DDS stays on this machine unless the user chose otherwise (an empty value is no choice).
ifeq ($(strip $(ROS_AUTOMATIC_DISCOVERY_RANGE)),)
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST
endif

.PHONY: bootstrap tune test bench simulate

bootstrap:
	@scripts/bootstrap.sh

tune: bootstrap
	$(BIN)/dronetune tune --params-file config/paper.yaml --out results --overwrite

simulate: bootstrap
	$(BIN)/dronetune simulate

# The suite also cross-checks the model against RotorPy and MuJoCo: the plants extra.
test:
	@scripts/bootstrap.sh plants
	$(BIN)/python -m pytest -q -p no:cacheprovider -n 2

bench: bootstrap
	$(BIN)/dronetune bench sim
	$(BIN)/dronetune bench moo
	$(BIN)/dronetune bench ros
	$(BIN)/dronetune bench robust
	$(BIN)/dronetune bench stacks
	@scripts/bootstrap.sh plants
	$(BIN)/dronetune bench plants
