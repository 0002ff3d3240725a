"""Planning methods of the AutoTAMP paper as agents, and the ``autotamp`` command line.

Note: another popular package (the OpenAI Agents SDK) is also imported as
``agents``; install autotamp in its own environment.
"""
