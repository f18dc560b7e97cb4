"""Looking at a catalogue through a sensor: contact sheets and the texture-feature difficulty
survey.
"""
