"""Speech: audio sources, voice activity, recognizers and the command vocabulary."""
