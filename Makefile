# cableloop: two commands do everything (README quickstart).
#   make demo   - create .venv if needed, install, run the main job on the default mechanism
#   make test   - same set-up, then the whole test suite
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.cableloop-installed
export MUJOCO_GL ?= egl
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST

.PHONY: demo test venv bench report clean

venv: $(STAMP)

$(STAMP): pyproject.toml constraints.txt .ci/venv.sh
	@sh .ci/venv.sh "$(PYTHON)" "$(VENV)"
	$(BIN)/python -m pip install --quiet -c constraints.txt -e '.[test]'
	@touch $@

demo: $(STAMP)
	$(BIN)/cableloop run

test: $(STAMP)
	$(BIN)/python -m pytest -q

bench: $(STAMP)
	for b in benchmarks/bench_*.py; do $(BIN)/python $$b || exit 1; done

report: $(STAMP)
	$(BIN)/cableloop report

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache
