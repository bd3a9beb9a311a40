#!/bin/bash
# A sweep or budget study as a job array: each task runs one cell into the same folder.
#   sbatch --array=1-N scripts/slurm/array.sbatch sweep|budget OUT_DIR [the study's flags]
# N is the number of cells: a sweep's grid cells, a budget study's evolutionary runs (a
# task out of range says how many there are). When every task has finished, the same
# command with --merge (`atta sweep|budget --out OUT_DIR [flags] --merge`) writes the
# tables and figures. Resubmitting the array continues unfinished cells (--resume).
#SBATCH --job-name=atta-array
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=32
#SBATCH --time=02:00:00
#SBATCH --output=atta-array-%A_%a.log
set -euo pipefail
usage="usage: sbatch --array=1-N array.sbatch sweep|budget OUT_DIR [flags]"
cmd=${1:?$usage}
out=${2:?$usage}
shift 2
case "$cmd" in
  sweep | budget) ;;
  *) echo "array.sbatch: the first argument is sweep or budget, not $cmd; $usage" >&2; exit 2 ;;
esac
# ATTA: the atta binary (default: `atta` on the PATH).
"${ATTA:-atta}" "$cmd" --out "$out" --array-task --resume \
  --threads "${SLURM_CPUS_PER_TASK:-1}" "$@"
