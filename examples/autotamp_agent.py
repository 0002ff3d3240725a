"""AutoTAMP (LLM translation + syntax and semantic checks + STL planner) on one benchmark case.

With a key:    ANTHROPIC_API_KEY=... python examples/autotamp_agent.py --llm anthropic:MODEL
With a script: python examples/autotamp_agent.py --llm scripted:answers.json
Local model:   python examples/autotamp_agent.py --llm openai:http://127.0.0.1:8080/v1#my-model
By hand:       python examples/autotamp_agent.py --llm human      (type each answer, end with '.')
Via files:     python examples/autotamp_agent.py --llm files:bridge   (answer bridge/req-NNN.json
               in bridge/resp-NNN.txt)
"""

import argparse
import sys

from agents import make_agent
from agents.episode import make_env, run_episode
from agents.llm import LLMError

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--llm", default="anthropic:claude-sonnet-4-5")
parser.add_argument("--method", default="autotamp")
parser.add_argument("--scenario", default="HouseWorld2")
parser.add_argument("--case", type=int, default=0)
args = parser.parse_args()

try:
    agent = make_agent(args.method, llm=args.llm)
    outcome = run_episode(agent, make_env(args.scenario, agent), case=args.case)
except (LLMError, ValueError, ImportError) as error:  # no key, a bad spec, a dead service
    print(f"autotamp_agent.py: {error}", file=sys.stderr)
    sys.exit(2)

for event in agent.trace:  # everything the method did, in order
    if event["kind"] == "llm":
        print(f"--- {event['stage']} ({event['output_tokens']} tokens)\n{event['response'][-400:]}")
    elif event["kind"] in ("planner", "semantic", "check"):
        print(f"--- {event['kind']}: { ({k: v for k, v in event.items() if k != 'kind'}) }")
print(f"\nsuccess={outcome['success']} robustness={outcome['robustness']:.3f}")
print(f"final STL: {outcome['final_stl']}")
print(f"LLM calls: {outcome['llm_calls']}, cost: ${outcome['cost_usd'] or 0:.4f}")
