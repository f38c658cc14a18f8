"""From images to appearance: affine and projective invariants, contours, moments, tracking."""
