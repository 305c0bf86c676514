"""What a reader sees: figures and interactive explorers."""
