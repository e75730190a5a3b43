# The default callbacks without the progress bar (logs of batch jobs, tests).
defaults:
  - default

rich_progress_bar: null
