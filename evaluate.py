"""Score any agent on any SkyGrip env with the 5 cm metric: ``skygrip-evaluate`` (see ``--help``)."""
from skygrip_agents.cli.evaluate import main

if __name__ == "__main__":
    main()
