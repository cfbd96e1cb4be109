"""One scene: the generator, target choice, map cropping, rigid placement, pictures."""
