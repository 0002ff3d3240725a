"""The AutoTAMP scenarios as Gymnasium and PettingZoo environments."""
