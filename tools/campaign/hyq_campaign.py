#!/usr/bin/env python3
"""hyq-campaign: many hyq-trial runs from a JSON SPEC, resumable, on this machine (a process
pool), through GNU parallel, or on a Slurm cluster (job arrays). See tools/campaign/README.md.
`--worker ...` (first argument) is the mode the parallel and slurm engines start per trial."""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

if __name__ == "__main__":
    if sys.argv[1:2] == ["--worker"]:
        from hyqcampaign.worker import main
        sys.exit(main(sys.argv[2:]))
    from hyqcampaign.cli import main
    sys.exit(main(sys.argv[1:]))
