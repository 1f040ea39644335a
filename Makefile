# cableloop: two commands do everything (README quickstart).
#   make demo   - create .venv if needed, install, run the main job on the default mechanism
#   make test   - same set-up, then the whole test suite (including the wheel smoke test:
#                 the built wheel installed into a fresh venv, used from outside the checkout)
# Also: make test-lowest  - the whole suite on Python 3.10 with the lowest dependency versions
#       make test-pythons - the wheel smoke test on every Python 3.10-3.13 found here
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.cableloop-installed
export MUJOCO_GL ?= egl
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST

.PHONY: demo test test-lowest test-pythons venv bench report clean

venv: $(STAMP)

$(STAMP): pyproject.toml constraints.txt .ci/venv.sh
	@sh .ci/venv.sh "$(PYTHON)" "$(VENV)"
	$(BIN)/python -m pip install --quiet -c constraints.txt -e '.[test]'
	@touch $@

demo: $(STAMP)
	$(BIN)/cableloop run

# Two passes: first everything that does not depend on wall-clock timing (model, physics,
# report, packaging, lock-step suites, bag files) on both cores; then, one at a time, the tests
# of real-time runs, signals, separate processes and recording at rate, which must not share the
# CPU with another test.
SERIAL_TESTS := $(addprefix tests/integration/,test_cli.py test_cli_errors.py test_driver_holds.py test_driver_pacing.py \
                  test_inputs_recorded.py test_lifecycle.py test_monitor_estimate.py test_off_the_happy_path.py \
                  test_parameters.py \
                  test_realtime_layout.py test_replay_suite.py test_standalone.py) \
                $(addprefix tests/bag/,test_crash.py test_recorder.py test_replay.py) \
                tests/campaign/test_campaign_cluster.py
test: $(STAMP)
	$(BIN)/python -m pytest -q -n 2 --dist loadfile $(SERIAL_TESTS:%=--ignore=%)
	$(BIN)/python -m pytest -q $(SERIAL_TESTS)

LOWEST_PYTHON ?= $(shell sh .ci/find-python.sh 3.10)
test-lowest:
	@test -n "$(LOWEST_PYTHON)" || { echo "error: no python3.10 found (set LOWEST_PYTHON=...)" >&2; exit 1; }
	@sh .ci/venv.sh "$(LOWEST_PYTHON)" .venv-lowest
	.venv-lowest/bin/python -m pip install --quiet -c constraints-lowest.txt -e '.[test]'
	.venv-lowest/bin/python -m pytest -q

test-pythons: $(STAMP)
	CABLELOOP_SMOKE_PYTHONS="$$(for v in 3.10 3.11 3.12 3.13; do sh .ci/find-python.sh $$v; done)" \
	  $(BIN)/python -m pytest -q tests/packaging

bench: $(STAMP)
	for b in benchmarks/bench_*.py; do $(BIN)/python $$b || exit 1; done

report: $(STAMP)
	$(BIN)/cableloop report

clean:
	rm -rf $(VENV) .venv-lowest build *.egg-info .pytest_cache
