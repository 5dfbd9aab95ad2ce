"""Submit the runs of a rendered campaign to Slurm as job arrays, and ask Slurm about them.

Layout, under a campaign directory ``OUT/<campaign>/`` (``campaign.json``, ``runs/<run_id>/``)::

    slurm/array-0001.sh      the sbatch script of one array
    slurm/array-0001.runs    its run ids, one a line: array task i runs line i + 1 (with
                             K runs per task, lines K i + 1 .. K i + K, one after the other)
    slurm/jobs.json          every submission (job id, script, list file, run ids, time, command)
    slurm/logs/%A_%a.out     Slurm's stdout / stderr of each task (.err)

A task is ``python -m cgscale run-task CAMPAIGN_DIR --list FILE --index $SLURM_ARRAY_TASK_ID``
with the Python that submitted, so the job uses the same environment. The run's own record
(``DONE.json`` / ``FAILED.json``, written by :func:`cgscale.dispatch.run_one.run_one`) decides
whether it succeeded; Slurm's state only says whether it is still queued or running.

The package, along its seams: :mod:`~cgscale.dispatch.slurm.script` (options, arrays, the
sbatch script), :mod:`~cgscale.dispatch.slurm.states` (squeue, sacct, job states),
:mod:`~cgscale.dispatch.slurm.ledger` (``jobs.json``, run lists),
:mod:`~cgscale.dispatch.slurm.submit` (submitting, choosing what to submit).
"""

from cgscale.dispatch.slurm.ledger import (
    JOBS_FILE,
    LOCK_FILE,
    read_jobs,
    task_run_id,
    task_run_ids,
)
from cgscale.dispatch.slurm.script import (
    ENTRY_MODULE,
    LIST_SUFFIX,
    LOGS_DIR,
    SCRIPT_SUFFIX,
    SLURM_DIR,
    TIME_MARGIN_S,
    ArrayPlan,
    Execution,
    SlurmOptions,
    parse_time_limit,
    plan_arrays,
    sbatch_script,
    slurm_dir,
    slurm_time,
)
from cgscale.dispatch.slurm.states import (
    _STATE_CODES,
    ACTIVE_STATES,
    COMMAND_TIMEOUT_S,
    FAILING_STATES,
    JobState,
    job_state,
    parse_state_lines,
    sacct_states,
    slurm_states,
    squeue_states,
)
from cgscale.dispatch.slurm.submit import (
    DEFAULT_ARRAY_LIMIT,
    ArrayJob,
    SubmitResult,
    active_runs,
    campaign_execution,
    campaign_name,
    default_array_limit,
    max_array_size,
    parse_job_id,
    runs_to_submit,
    submit,
)

__all__ = [
    "ACTIVE_STATES",
    "COMMAND_TIMEOUT_S",
    "DEFAULT_ARRAY_LIMIT",
    "ENTRY_MODULE",
    "FAILING_STATES",
    "JOBS_FILE",
    "LIST_SUFFIX",
    "LOCK_FILE",
    "LOGS_DIR",
    "SCRIPT_SUFFIX",
    "SLURM_DIR",
    "TIME_MARGIN_S",
    "_STATE_CODES",
    "ArrayJob",
    "ArrayPlan",
    "Execution",
    "JobState",
    "SlurmOptions",
    "SubmitResult",
    "active_runs",
    "campaign_execution",
    "campaign_name",
    "default_array_limit",
    "job_state",
    "max_array_size",
    "parse_job_id",
    "parse_state_lines",
    "parse_time_limit",
    "plan_arrays",
    "read_jobs",
    "runs_to_submit",
    "sacct_states",
    "sbatch_script",
    "slurm_dir",
    "slurm_states",
    "slurm_time",
    "squeue_states",
    "submit",
    "task_run_id",
    "task_run_ids",
]
