"""The human side: counterbalanced designs, the experimenter GUI, touch coding."""
