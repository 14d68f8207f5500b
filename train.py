"""Train RL baselines and imitation policies on the SkyGrip envs: ``skygrip-train`` (see ``--help``)."""
from skygrip_agents.cli.train import main

if __name__ == "__main__":
    main()
