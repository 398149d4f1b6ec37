# @package _global_
# Neural fitted Q between minibatches (section 4.2): "For the gradient update in
# backpropagation, we used Moller's scaled conjugate gradient update (SCG) with a maximum
# number of iterations of 20 to avoid overfitting." Primary: the network is trained on from
# its current weights each minibatch (agent.warm_start true): a cap against overfitting
# presumes training that accumulates. This reading: a network initialised afresh for every
# minibatch (agent.warm_start false).
reading: nn_reinit
reading_when: {agent.blend: replace}
reading_sets: {agent.warm_start: false}
