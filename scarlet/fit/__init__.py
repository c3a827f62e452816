"""``scarlet fit``: the fit file and the search for settings that match an observed aggregate."""
