"""Camera: Cycles' projection and thin lens, and the pixel filter."""
