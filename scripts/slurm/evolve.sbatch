#!/bin/bash
# One evolutionary run over MPI: one atta rank per task, each with its CPUs as threads.
#   sbatch scripts/slurm/evolve.sbatch OUT_DIR --behaviour generalist [more atta evolve flags]
# Resubmitting the same command continues the run (--resume) after a time limit.
#SBATCH --job-name=atta-evolve
#SBATCH --nodes=4
#SBATCH --ntasks-per-node=1
#SBATCH --cpus-per-task=32
#SBATCH --time=02:00:00
#SBATCH --output=atta-evolve-%j.log
set -euo pipefail
out=${1:?usage: sbatch evolve.sbatch OUT_DIR --behaviour B [atta evolve flags]}
shift
# ATTA: the atta binary built with `--features mpi` (default: `atta` on the PATH).
srun --mpi=pmix "${ATTA:-atta}" evolve --out "$out" --resume \
  --threads "${SLURM_CPUS_PER_TASK:-1}" --mpi "$@"
