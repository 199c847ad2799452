# Print one line per round to the terminal; store nothing.
name: console
uri: null
experiment: null
artifacts: false
figures: false
progress: true
background: false
