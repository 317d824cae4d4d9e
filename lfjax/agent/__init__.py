"""The learner: Q-networks, replay buffers (PER and uniform) and the DQN update."""
