"""What the world (grasplab.sim) and the laws (grasplab.controllers) share: the hand's signal
vocabulary (signals), the parameter machinery (params), the assumption register (register),
the tick's kernel decorator and its caches (jit) and fixed-order maths (fixedmath). It imports
neither of them."""
