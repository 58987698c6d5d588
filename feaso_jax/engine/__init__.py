"""The match engine: pitch model, players, kicks, referee, the ball's physics and the batched
rollout."""
