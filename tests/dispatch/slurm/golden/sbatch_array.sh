#!/bin/bash
# cgscale: campaign smoke, array 1, 5 runs;
# task i runs the run id on line i + 1 of array-0001.runs
#SBATCH --job-name=cgscale-smoke
#SBATCH --array=0-4%2
#SBATCH --output={CAMPAIGN_DIR}/slurm/logs/%A_%a.out
#SBATCH --error={CAMPAIGN_DIR}/slurm/logs/%A_%a.err
#SBATCH --time=0-00:35:00
#SBATCH --partition=debug
#SBATCH --ntasks=2
#SBATCH --cpus-per-task=1
#SBATCH --mem=2G
#SBATCH --account=proj
set -euo pipefail
cd {CAMPAIGN_DIR}
exec {PYTHON} -m cgscale run-task {CAMPAIGN_DIR} --list {CAMPAIGN_DIR}/slurm/array-0001.runs --index "$SLURM_ARRAY_TASK_ID"
