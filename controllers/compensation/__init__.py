"""Chapter 5: the joints' models, margins, gain and lag design, loop simulation, §5.6."""
