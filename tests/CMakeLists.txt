# Filled in below as tests land.
