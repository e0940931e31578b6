#!/usr/bin/env bash
# Run one cosmic-ray configuration: a fresh session, every mutant, then the report.
set -euo pipefail
config=${1:?usage: mutation/run.sh mutation/<group>.toml}
session=${config%.toml}.sqlite
rm -f "$session"
cosmic-ray init "$config" "$session"
python "$(dirname "$0")/skip_annotations.py" "$session"   # equivalent mutants: never evaluated
cr-filter-pragma "$session"   # lines marked "# pragma: no mutate" (equivalent; the reason is beside them)
cr-filter-operators "$session" "$config"   # operators a configuration excludes (kernels_*.toml: RemoveDecorator)
if [[ -n "${SAMPLE:-}" ]]; then   # SAMPLE=N: a uniform random sample of N mutants (SEED=S)
    python "$(dirname "$0")/sample_session.py" "$session" "$SAMPLE" --seed "${SEED:-0}" \
        --definitions "${DEFINITIONS:-}"   # DEFINITIONS=f,g: only mutants inside those functions
fi
cosmic-ray baseline "$config" || { echo "the tests fail without mutations" >&2; exit 1; }
cosmic-ray exec "$config" "$session"
cr-report "$session" --show-pending | tail -n 40
cr-rate "$session"
