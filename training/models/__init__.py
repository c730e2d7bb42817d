"""Generative models of thesis chapters 6-7 (tables 8.5, 8.7) and the baselines of §8.1.2
(tables 8.8-8.10): the config, the torch modules (model: the autoencoders and SVAE;
predictor: ERD, LSTM3LR), the shared training loop (loop) and each family's steps (train,
predictor_train), checkpoints (and load_trained), the §8.2.4 style classifier (styleclf) and
which models are trained and shipped (shipped)."""
