"""Agent models, the controller contract, the barrier-Lyapunov function, the controllers
and message passing."""
