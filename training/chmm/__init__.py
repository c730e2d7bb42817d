"""Contextual HMMs (thesis chapter 4): ergodic Gaussian HMMs and CHMMs whose state means are
μⱼ = μ̄ⱼ + Wⱼθ (eq. 4.1) with learned context (style) vectors θ (eq. 4.7, algorithm 2).

  sequences         packing variable-length sequences, input checks
  gaussian          full-covariance Gaussian log-densities, eigenvalue flooring
  forward_backward  log-space forward–backward, vectorised across sequences and states
  params            the parameter arrays of a set of (C)HMMs and their initialisation
  em                E-step statistics and the M-steps (HMM, eq. 4.2 W step, eq. 4.7 θ step)
  train             Baum–Welch for HMMs, algorithm 2 for CHMMs, scoring (eq. 4.5)
  features          pose vectors → PCA-20 frames
  experiment        `python -m training chmm`: thesis §4.4 on the prepared dataset, in resumable stages
  summary           the stages' scores → accuracies, the confusable pair, out-of-set ROC
  plots             the figures 4.4–4.8 of the experiment
  run               the `chmm` command: experiment → docs/results/chmm.json + figures
  export            `chmm-export` / `chmm-fixtures`: public/chmm for the app, the parity fixture
"""
