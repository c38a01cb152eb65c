"""The gait synthesizer (thesis section 3.2): its rule base generated from wave-gait
patterns, the rewards, the GSM / GEM / GMM controller built on :mod:`gaitsynth.garic`,
training in sessions, and checkpoints."""

from gaitsynth.synth.checkpoint import load_checkpoint, save_checkpoint
from gaitsynth.synth.synthesizer import GaitSynthesizer, SynthesizerConfig
from gaitsynth.synth.training import SessionResult, train

__all__ = [
    "GaitSynthesizer",
    "SessionResult",
    "SynthesizerConfig",
    "load_checkpoint",
    "save_checkpoint",
    "train",
]
