"""What a tracker on the self-driving car reports of the true motion."""
