"""The science package's speed and accuracy figures (`make bench`), kept out of `wheelchair`.

`bench` measures; `baseline` is the pre-issue-12 kernel, kept only for the ratio against it.
"""
