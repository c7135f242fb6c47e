"""Drake: the leg as a MultibodyPlant and its replays, behind the same contract as MuJoCo's."""
