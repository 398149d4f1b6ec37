"""Agents: the learning loop of one algorithm each.

- :mod:`sbrl.agents.fitted_q` — minibatch fitted Q: RVM-RL (Algorithm 2), neural fitted Q.
- :mod:`sbrl.agents.replay_rvm` — chapter 5's RVM-RL: one RVM, relevant experience replay,
  continuous actions by RV sampling or gradient search (:mod:`sbrl.action_search`).
- :mod:`sbrl.agents.common` — state-action inputs, transition batches, greedy evaluation.

An agent reports progress through one callback, ``log(step, metrics)``, so the same agent
runs under tests, Hydra and notebooks alike.
"""
