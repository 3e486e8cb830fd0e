#!/usr/bin/env bash
# valgrind (memcheck, --leak-check=full) on every FMU's shipped binary, FMI 2.0 and FMI 3.0:
# instantiate / simulate / serialize-deserialize-restore / reset / free cycles (ME and CS),
# then a fuzzing run (tests/fuzz/fmi_fuzz.c, tests/fuzz/fmi3_fuzz.c). Prints memcheck's
# error and leak summary per FMU; exits non-zero on any error or lost byte.
#
#   scripts/valgrind_check.sh [CYCLES [FUZZ_CALLS]]      (defaults: 10 cycles, 50000 calls)
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-.venv/bin/python}
CYCLES=${1:-10}
CALLS=${2:-50000}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# build the fuzzer against each FMU (no sanitizers: valgrind checks the shipped binary)
"$PYTHON" - "$work" > "$work/targets" <<'PY'
import sys
from pathlib import Path
sys.path.insert(0, "tests")
from fuzz.harness import prepare
from interop_cases import ALL_FMUS, fmu_of
for version in (2, 3):
    for case in ALL_FMUS:
        label = f"{case}@fmi{version}"
        t = prepare(fmu_of(case, version), Path(sys.argv[1]) / label.replace(":", "_"),
                    sanitize=False)
        print(label, t.fuzzer, t.library, repr(1e-3 * t.step), repr(0.1 * t.step))
PY

memcheck=(valgrind --tool=memcheck --leak-check=full --show-leak-kinds=definite,indirect,possible
          --errors-for-leak-kinds=definite,indirect,possible --track-origins=yes --error-exitcode=99)
failed=0
printf '%-26s %-7s %8s %10s %12s %12s %12s\n' FMU run calls errors definitely indirectly possibly
while read -r case fuzzer lib cycle_step fuzz_step; do
    for run in cycles fuzz; do
        log="$work/${case/:/_}.$run.log"
        if [ "$run" = cycles ]; then
            args=(cycles "$CYCLES" 50 "$cycle_step"); calls="-"
        else
            args=(fuzz 4242 "$CALLS" "$fuzz_step"); calls=$CALLS
        fi
        rc=0
        "${memcheck[@]}" "$fuzzer" "$lib" "${args[@]}" > "$log.out" 2> "$log" || rc=$?
        errors=$(sed -n 's/.*ERROR SUMMARY: \([0-9]*\) errors.*/\1/p' "$log" | tail -1)
        lost() { sed -n "s/.*$1 lost: \([0-9,]*\) bytes.*/\1/p" "$log" | tail -1; }
        def=$(lost definitely); ind=$(lost indirectly); pos=$(lost possibly)
        printf '%-26s %-7s %8s %10s %12s %12s %12s\n' "$case" "$run" "$calls" "${errors:-?}" \
            "${def:-0}" "${ind:-0}" "${pos:-0}"
        if [ "$rc" -ne 0 ] || [ "${errors:-1}" != 0 ]; then
            failed=1
            tail -40 "$log" >&2
        fi
    done
done < "$work/targets"
if [ "$failed" -ne 0 ]; then echo "valgrind found problems"; exit 1; fi
echo "valgrind: 0 errors, no lost memory"
