#!/bin/bash
# The whole study over MPI: one atta rank per task, each with its CPUs as threads.
#   sbatch scripts/slurm/reproduce.sbatch OUT_DIR [more atta reproduce flags, e.g. --runs 30]
# --resume starts the study if the folder is new and continues it when the job is
# resubmitted after hitting its time limit (finished runs are not redone).
#SBATCH --job-name=atta-study
#SBATCH --nodes=4
#SBATCH --ntasks-per-node=1
#SBATCH --cpus-per-task=32
#SBATCH --time=02:00:00
#SBATCH --output=atta-study-%j.log
set -euo pipefail
out=${1:?usage: sbatch reproduce.sbatch OUT_DIR [atta reproduce flags]}
shift
# ATTA: the atta binary built with `--features mpi` (default: `atta` on the PATH).
srun --mpi=pmix "${ATTA:-atta}" reproduce --out "$out" --resume \
  --threads "${SLURM_CPUS_PER_TASK:-1}" --mpi "$@"
