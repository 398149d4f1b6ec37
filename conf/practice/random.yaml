# @package agent.practice
# Practice by random sampling (section 6.2.2: "Random sampling can be used when there is no
# simulation model"): L states uniform in a box (state_low .. state_high; null: the env's state
# bounds), each with a uniformly random action, the env put in that state and stepped once.
# Targets: the state change s' - s ("In the practice stage, a regular RVM predicts state
# changes", 6.2.2; the text does not say which target its random practice used). One RVM per
# state dimension on inputs (s, a); the fixed basis is the union of their RVs (sbrl.practice).
defaults:
  - practice_schema
  - _self_
mode: random
target: change
n_samples: 1000
state_low: null
state_high: null
gamma: ${fa.gamma}   # "The RBF kernel parameter gamma_k is not changed" between practice and fRVM-RL
max_iter: 100        # "the maximum number of iterations is limited to 100"
tol: 1.0e-5
initial_weights: practice
