"""Generative models of thesis chapters 6-7 (tables 8.5, 8.7): the config, the torch
modules (model), their training loop (train), checkpoints, the §8.2.4 style classifier
(styleclf) and which models are trained and shipped (shipped)."""
