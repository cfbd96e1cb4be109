"""Scene writers for dataset formats (the inverse of the runtime's readers, for what each format holds)."""
