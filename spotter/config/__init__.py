"""The run configuration: one typed tree (`run.RunConfig`), presets as TOML files (`presets`), the checked
dict conversion they share (`tree`), and the loader of runs from before the tree (`legacy`)."""
