#!/usr/bin/env bash
# Every scenario of docs/experiments.md, one after the other: scripts/scenarios.sh [N...]
# (default 1 2 3 4 5 6 7 8; scenario 2 needs scenario 1's summaries). See scripts/scenario.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
begin=$SECONDS
for n in "${@:-1 2 3 4 5 6 7 8}"; do
    for m in $n; do
        scripts/scenario.sh "$m"
    done
done
echo "all scenarios $((SECONDS - begin)) s"
