"""What the robot is asked to do, below the synthesizer and the Gymnasium envs alike:
the rewards and their failure rule (``rewards``) and task shares to operation modes
(``modes``)."""
