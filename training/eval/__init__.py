"""Evaluation of the trained models: the sanity report (sanity); the chapter-8 suite goes here."""
